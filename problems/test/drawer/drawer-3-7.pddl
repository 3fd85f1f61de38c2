; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: drawer
; objects: 3
; seed: 1
; index: 7
; redraws: 2
; scene: drawer-3-7.scene.json
(define (problem drawer-3-7)
  (:domain kitchen)
  (:objects
    cylinder_1 box_1 cup_1 - movable
    drawer_1 - drawer
    table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (container drawer_1)
    (hand-empty)
    (inside box_1 drawer_1)
    (inside cylinder_1 drawer_1)
    (on cup_1 table)
    (opened drawer_1)
  )
  (:goal (and
    (closed drawer_1)
    (on cylinder_1 table)
  ))
)
