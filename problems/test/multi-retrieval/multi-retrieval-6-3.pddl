; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: multi-retrieval
; objects: 6
; seed: 1
; index: 3
; redraws: 0
; scene: multi-retrieval-6-3.scene.json
(define (problem multi-retrieval-6-3)
  (:domain kitchen)
  (:objects
    bowl_1 cylinder_1 cylinder_2 cup_1 cup_2 cylinder_3 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking bowl_1 cylinder_1)
    (blocking cup_2 bowl_1)
    (blocking cup_2 cup_1)
    (blocking cup_2 cylinder_1)
    (blocking cup_2 cylinder_3)
    (blocking cylinder_2 bowl_1)
    (blocking cylinder_2 cup_1)
    (blocking cylinder_2 cylinder_1)
    (blocking cylinder_2 cylinder_3)
    (container bin_1)
    (container bowl_1)
    (hand-empty)
    (inside cylinder_1 bowl_1)
    (on bowl_1 shelf_low)
    (on cup_1 shelf_low)
    (on cup_2 shelf_low)
    (on cylinder_2 shelf_low)
    (on cylinder_3 shelf_low)
  )
  (:goal (and
    (on cylinder_1 table)
  ))
)
