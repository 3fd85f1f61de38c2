; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 2
; seed: 1
; index: 12
; redraws: 1
; scene: retrieval-2-12.scene.json
(define (problem retrieval-2-12)
  (:domain kitchen)
  (:objects
    cylinder_1 mug_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking mug_1 cylinder_1)
    (container bin_1)
    (hand-empty)
    (on cylinder_1 shelf_low)
    (on mug_1 shelf_low)
  )
  (:goal (and
    (on cylinder_1 table)
  ))
)
