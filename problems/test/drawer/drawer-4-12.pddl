; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: drawer
; objects: 4
; seed: 1
; index: 12
; redraws: 2
; scene: drawer-4-12.scene.json
(define (problem drawer-4-12)
  (:domain kitchen)
  (:objects
    mesh_1 box_1 cup_1 box_2 - movable
    drawer_1 - drawer
    table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (container drawer_1)
    (hand-empty)
    (inside box_1 drawer_1)
    (inside cup_1 drawer_1)
    (inside mesh_1 drawer_1)
    (on box_2 table)
    (opened drawer_1)
  )
  (:goal (and
    (closed drawer_1)
    (on mesh_1 table)
  ))
)
