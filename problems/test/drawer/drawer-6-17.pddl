; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: drawer
; objects: 6
; seed: 1
; index: 17
; redraws: 0
; scene: drawer-6-17.scene.json
(define (problem drawer-6-17)
  (:domain kitchen)
  (:objects
    mesh_1 box_1 cylinder_1 box_2 mesh_2 cylinder_2 - movable
    drawer_1 - drawer
    table - fixed
    bin_1 - bin
  )
  (:init
    (closed drawer_1)
    (container bin_1)
    (container drawer_1)
    (hand-empty)
    (inside box_1 drawer_1)
    (inside cylinder_1 drawer_1)
    (inside mesh_1 drawer_1)
    (on box_2 table)
    (on cylinder_2 table)
    (on mesh_2 table)
  )
  (:goal (and
    (closed drawer_1)
    (on mesh_1 table)
  ))
)
