; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: drawer
; objects: 6
; seed: 1
; index: 10
; redraws: 0
; scene: drawer-6-10.scene.json
(define (problem drawer-6-10)
  (:domain kitchen)
  (:objects
    box_1 box_2 box_3 mesh_1 mesh_2 box_4 - movable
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
    (inside box_2 drawer_1)
    (inside box_3 drawer_1)
    (on box_4 table)
    (on mesh_1 table)
    (on mesh_2 table)
  )
  (:goal (and
    (closed drawer_1)
    (on box_1 table)
  ))
)
