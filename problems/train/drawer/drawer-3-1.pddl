; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: drawer
; objects: 3
; seed: 0
; index: 1
; redraws: 0
; scene: drawer-3-1.scene.json
(define (problem drawer-3-1)
  (:domain kitchen)
  (:objects
    cup_1 mesh_1 mesh_2 - movable
    drawer_1 - drawer
    table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (container drawer_1)
    (hand-empty)
    (inside cup_1 drawer_1)
    (on mesh_1 table)
    (on mesh_2 table)
    (opened drawer_1)
  )
  (:goal (and
    (closed drawer_1)
    (on cup_1 table)
  ))
)
