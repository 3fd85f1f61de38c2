; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: drawer
; objects: 4
; seed: 1
; index: 19
; redraws: 0
; scene: drawer-4-19.scene.json
(define (problem drawer-4-19)
  (:domain kitchen)
  (:objects
    box_1 cup_1 mesh_1 box_2 - movable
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
    (inside cup_1 drawer_1)
    (on box_2 table)
    (on mesh_1 table)
  )
  (:goal (and
    (closed drawer_1)
    (on box_1 table)
  ))
)
