; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: drawer
; objects: 6
; seed: 1
; index: 16
; redraws: 2
; scene: drawer-6-16.scene.json
(define (problem drawer-6-16)
  (:domain kitchen)
  (:objects
    cylinder_1 cup_1 mesh_1 cup_2 cylinder_2 cup_3 - movable
    drawer_1 - drawer
    table - fixed
    bin_1 - bin
  )
  (:init
    (closed drawer_1)
    (container bin_1)
    (container drawer_1)
    (hand-empty)
    (inside cup_1 drawer_1)
    (inside cylinder_1 drawer_1)
    (on cup_2 table)
    (on cup_3 table)
    (on cylinder_2 table)
    (on mesh_1 table)
  )
  (:goal (and
    (closed drawer_1)
    (on cylinder_1 table)
  ))
)
