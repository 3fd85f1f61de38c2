; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 3
; seed: 1
; index: 9
; redraws: 0
; scene: retrieval-3-9.scene.json
(define (problem retrieval-3-9)
  (:domain kitchen)
  (:objects
    mug_1 cylinder_1 cylinder_2 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking cylinder_1 mug_1)
    (blocking cylinder_2 cylinder_1)
    (blocking cylinder_2 mug_1)
    (container bin_1)
    (hand-empty)
    (on cylinder_1 shelf_low)
    (on cylinder_2 shelf_low)
    (on mug_1 shelf_low)
  )
  (:goal (and
    (on mug_1 table)
  ))
)
