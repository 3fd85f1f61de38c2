; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: drawer
; objects: 3
; seed: 1
; index: 14
; redraws: 0
; scene: drawer-3-14.scene.json
(define (problem drawer-3-14)
  (:domain kitchen)
  (:objects
    mesh_1 mesh_2 cup_1 - movable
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
    (inside mesh_1 drawer_1)
    (inside mesh_2 drawer_1)
  )
  (:goal (and
    (closed drawer_1)
    (on mesh_1 table)
  ))
)
