; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: drawer
; objects: 4
; seed: 1
; index: 8
; redraws: 2
; scene: drawer-4-8.scene.json
(define (problem drawer-4-8)
  (:domain kitchen)
  (:objects
    cylinder_1 box_1 cup_1 mesh_1 - movable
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
    (inside cup_1 drawer_1)
    (inside cylinder_1 drawer_1)
    (on mesh_1 table)
  )
  (:goal (and
    (closed drawer_1)
    (on cylinder_1 table)
  ))
)
