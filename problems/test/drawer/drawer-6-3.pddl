; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: drawer
; objects: 6
; seed: 1
; index: 3
; redraws: 1
; scene: drawer-6-3.scene.json
(define (problem drawer-6-3)
  (:domain kitchen)
  (:objects
    cup_1 box_1 box_2 cup_2 box_3 mesh_1 - movable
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
    (inside cup_1 drawer_1)
    (on box_3 table)
    (on cup_2 table)
    (on mesh_1 table)
  )
  (:goal (and
    (closed drawer_1)
    (on cup_1 table)
  ))
)
