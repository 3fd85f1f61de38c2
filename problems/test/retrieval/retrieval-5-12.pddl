; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 5
; seed: 1
; index: 12
; redraws: 1
; scene: retrieval-5-12.scene.json
(define (problem retrieval-5-12)
  (:domain kitchen)
  (:objects
    mesh_1 box_1 mesh_2 mesh_3 mug_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking box_1 mesh_1)
    (blocking box_1 mesh_3)
    (blocking box_1 mug_1)
    (blocking mesh_2 mesh_1)
    (blocking mesh_2 mesh_3)
    (blocking mesh_2 mug_1)
    (blocking mesh_3 mesh_1)
    (blocking mug_1 mesh_1)
    (container bin_1)
    (hand-empty)
    (on box_1 shelf_low)
    (on mesh_1 shelf_low)
    (on mesh_2 shelf_low)
    (on mesh_3 shelf_low)
    (on mug_1 shelf_low)
  )
  (:goal (and
    (on mesh_1 table)
  ))
)
