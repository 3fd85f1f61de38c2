; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 4
; seed: 1
; index: 18
; redraws: 2
; scene: retrieval-4-18.scene.json
(define (problem retrieval-4-18)
  (:domain kitchen)
  (:objects
    cylinder_1 mug_1 cylinder_2 mug_2 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking cylinder_2 cylinder_1)
    (blocking mug_1 cylinder_1)
    (blocking mug_2 cylinder_1)
    (container bin_1)
    (hand-empty)
    (on cylinder_1 shelf_low)
    (on cylinder_2 shelf_low)
    (on mug_1 shelf_low)
    (on mug_2 shelf_low)
  )
  (:goal (and
    (on cylinder_1 table)
  ))
)
