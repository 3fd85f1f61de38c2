; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: drawer
; objects: 5
; seed: 0
; index: 1
; redraws: 3
; scene: drawer-5-1.scene.json
(define (problem drawer-5-1)
  (:domain kitchen)
  (:objects
    box_1 box_2 mesh_1 cup_1 cup_2 - movable
    drawer_1 - drawer
    table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (container drawer_1)
    (hand-empty)
    (inside box_1 drawer_1)
    (on box_2 table)
    (on cup_1 table)
    (on cup_2 table)
    (on mesh_1 table)
    (opened drawer_1)
  )
  (:goal (and
    (closed drawer_1)
    (on box_1 table)
  ))
)
