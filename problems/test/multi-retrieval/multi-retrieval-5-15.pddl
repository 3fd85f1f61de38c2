; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: multi-retrieval
; objects: 5
; seed: 1
; index: 15
; redraws: 1
; scene: multi-retrieval-5-15.scene.json
(define (problem multi-retrieval-5-15)
  (:domain kitchen)
  (:objects
    bowl_1 cylinder_1 mug_1 cylinder_2 cylinder_3 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking bowl_1 cylinder_1)
    (blocking bowl_1 cylinder_2)
    (blocking cylinder_1 cylinder_2)
    (blocking cylinder_3 bowl_1)
    (blocking cylinder_3 cylinder_1)
    (blocking cylinder_3 cylinder_2)
    (blocking mug_1 cylinder_2)
    (container bin_1)
    (container bowl_1)
    (hand-empty)
    (inside cylinder_1 bowl_1)
    (on bowl_1 shelf_low)
    (on cylinder_2 shelf_low)
    (on cylinder_3 shelf_low)
    (on mug_1 shelf_low)
  )
  (:goal (and
    (on cylinder_1 table)
  ))
)
