; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: drawer
; objects: 6
; seed: 1
; index: 10
; redraws: 1
; scene: drawer-6-10.scene.json
(define (problem drawer-6-10)
  (:domain kitchen)
  (:objects
    mesh_1 mesh_2 box_1 cup_1 mesh_3 cylinder_1 - movable
    drawer_1 - drawer
    table - fixed
    bin_1 - bin
  )
  (:init
    (closed drawer_1)
    (container bin_1)
    (container drawer_1)
    (hand-empty)
    (inside mesh_1 drawer_1)
    (inside mesh_2 drawer_1)
    (on box_1 table)
    (on cup_1 table)
    (on cylinder_1 table)
    (on mesh_3 table)
  )
  (:goal (and
    (closed drawer_1)
    (on mesh_1 table)
  ))
)
