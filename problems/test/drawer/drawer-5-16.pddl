; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: drawer
; objects: 5
; seed: 1
; index: 16
; redraws: 0
; scene: drawer-5-16.scene.json
(define (problem drawer-5-16)
  (:domain kitchen)
  (:objects
    mesh_1 mesh_2 mesh_3 mesh_4 cup_1 - movable
    drawer_1 - drawer
    table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (container drawer_1)
    (hand-empty)
    (inside mesh_1 drawer_1)
    (on cup_1 table)
    (on mesh_2 table)
    (on mesh_3 table)
    (on mesh_4 table)
    (opened drawer_1)
  )
  (:goal (and
    (closed drawer_1)
    (on mesh_1 table)
  ))
)
