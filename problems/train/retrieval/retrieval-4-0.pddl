; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 4
; seed: 0
; index: 0
; redraws: 0
; scene: retrieval-4-0.scene.json
(define (problem retrieval-4-0)
  (:domain kitchen)
  (:objects
    mesh_1 mug_1 mesh_2 mesh_3 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking mesh_2 mesh_1)
    (blocking mesh_2 mesh_3)
    (blocking mesh_2 mug_1)
    (blocking mesh_3 mesh_1)
    (blocking mesh_3 mug_1)
    (blocking mug_1 mesh_1)
    (container bin_1)
    (hand-empty)
    (on mesh_1 shelf_low)
    (on mesh_2 shelf_low)
    (on mesh_3 shelf_low)
    (on mug_1 shelf_low)
  )
  (:goal (and
    (on mesh_1 table)
  ))
)
