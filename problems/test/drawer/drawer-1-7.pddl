; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: drawer
; objects: 1
; seed: 1
; index: 7
; redraws: 1
; scene: drawer-1-7.scene.json
(define (problem drawer-1-7)
  (:domain kitchen)
  (:objects
    mesh_1 - movable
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
  )
  (:goal (and
    (closed drawer_1)
    (on mesh_1 table)
  ))
)
