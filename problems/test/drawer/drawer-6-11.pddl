; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: drawer
; objects: 6
; seed: 1
; index: 11
; redraws: 0
; scene: drawer-6-11.scene.json
(define (problem drawer-6-11)
  (:domain kitchen)
  (:objects
    mesh_1 box_1 mesh_2 cup_1 mesh_3 cup_2 - movable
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
    (on cup_1 table)
    (on cup_2 table)
    (on mesh_2 table)
    (on mesh_3 table)
    (opened drawer_1)
  )
  (:goal (and
    (closed drawer_1)
    (on mesh_1 table)
  ))
)
