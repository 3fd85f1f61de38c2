; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 3
; seed: 1
; index: 14
; redraws: 0
; scene: retrieval-3-14.scene.json
(define (problem retrieval-3-14)
  (:domain kitchen)
  (:objects
    cup_1 mug_1 mesh_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking mesh_1 cup_1)
    (blocking mesh_1 mug_1)
    (blocking mug_1 cup_1)
    (container bin_1)
    (hand-empty)
    (on cup_1 shelf_low)
    (on mesh_1 shelf_low)
    (on mug_1 shelf_low)
  )
  (:goal (and
    (on cup_1 table)
  ))
)
