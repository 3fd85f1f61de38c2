; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: drawer
; objects: 6
; seed: 1
; index: 13
; redraws: 0
; scene: drawer-6-13.scene.json
(define (problem drawer-6-13)
  (:domain kitchen)
  (:objects
    cylinder_1 mesh_1 box_1 box_2 box_3 mesh_2 - movable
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
    (on box_3 table)
    (on mesh_2 table)
  )
  (:goal (and
    (closed drawer_1)
    (on cylinder_1 table)
  ))
)
