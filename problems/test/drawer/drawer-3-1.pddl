; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: drawer
; objects: 3
; seed: 1
; index: 1
; redraws: 2
; scene: drawer-3-1.scene.json
(define (problem drawer-3-1)
  (:domain kitchen)
  (:objects
    cylinder_1 cup_1 cup_2 - movable
    drawer_1 - drawer
    table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (container drawer_1)
    (hand-empty)
    (inside cup_1 drawer_1)
    (inside cylinder_1 drawer_1)
    (on cup_2 table)
    (opened drawer_1)
  )
  (:goal (and
    (closed drawer_1)
    (on cylinder_1 table)
  ))
)
