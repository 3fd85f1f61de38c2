; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 4
; seed: 1
; index: 1
; redraws: 0
; scene: retrieval-4-1.scene.json
(define (problem retrieval-4-1)
  (:domain kitchen)
  (:objects
    cylinder_1 mesh_1 mesh_2 mesh_3 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking mesh_1 cylinder_1)
    (blocking mesh_2 cylinder_1)
    (blocking mesh_2 mesh_1)
    (blocking mesh_2 mesh_3)
    (blocking mesh_3 cylinder_1)
    (container bin_1)
    (hand-empty)
    (on cylinder_1 shelf_low)
    (on mesh_1 shelf_low)
    (on mesh_2 shelf_low)
    (on mesh_3 shelf_low)
  )
  (:goal (and
    (on cylinder_1 table)
  ))
)
