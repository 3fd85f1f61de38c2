; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: drawer
; objects: 5
; seed: 1
; index: 19
; redraws: 0
; scene: drawer-5-19.scene.json
(define (problem drawer-5-19)
  (:domain kitchen)
  (:objects
    mesh_1 box_1 cylinder_1 cylinder_2 cylinder_3 - movable
    drawer_1 - drawer
    table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (container drawer_1)
    (hand-empty)
    (inside box_1 drawer_1)
    (inside mesh_1 drawer_1)
    (on cylinder_1 table)
    (on cylinder_2 table)
    (on cylinder_3 table)
    (opened drawer_1)
  )
  (:goal (and
    (closed drawer_1)
    (on mesh_1 table)
  ))
)
