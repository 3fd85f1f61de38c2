; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 4
; seed: 1
; index: 3
; redraws: 0
; scene: retrieval-4-3.scene.json
(define (problem retrieval-4-3)
  (:domain kitchen)
  (:objects
    mesh_1 mesh_2 box_1 cylinder_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking box_1 mesh_1)
    (blocking box_1 mesh_2)
    (blocking cylinder_1 mesh_1)
    (blocking cylinder_1 mesh_2)
    (blocking mesh_2 mesh_1)
    (container bin_1)
    (hand-empty)
    (on box_1 shelf_low)
    (on cylinder_1 shelf_low)
    (on mesh_1 shelf_low)
    (on mesh_2 shelf_low)
  )
  (:goal (and
    (on mesh_1 table)
  ))
)
