; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: multi-retrieval
; objects: 5
; seed: 1
; index: 6
; redraws: 4
; scene: multi-retrieval-5-6.scene.json
(define (problem multi-retrieval-5-6)
  (:domain kitchen)
  (:objects
    bowl_1 cup_1 mug_1 cylinder_1 cup_2 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking bowl_1 cup_1)
    (blocking bowl_1 cup_2)
    (blocking cup_1 cup_2)
    (blocking cylinder_1 cup_1)
    (blocking cylinder_1 cup_2)
    (blocking mug_1 cup_2)
    (container bin_1)
    (container bowl_1)
    (hand-empty)
    (inside cup_1 bowl_1)
    (on bowl_1 shelf_low)
    (on cup_2 shelf_low)
    (on cylinder_1 shelf_low)
    (on mug_1 shelf_low)
  )
  (:goal (and
    (on cup_1 table)
  ))
)
