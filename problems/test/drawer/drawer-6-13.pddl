; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: drawer
; objects: 6
; seed: 1
; index: 13
; redraws: 2
; scene: drawer-6-13.scene.json
(define (problem drawer-6-13)
  (:domain kitchen)
  (:objects
    box_1 box_2 cup_1 cup_2 cylinder_1 cup_3 - movable
    drawer_1 - drawer
    table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (container drawer_1)
    (hand-empty)
    (inside box_1 drawer_1)
    (inside box_2 drawer_1)
    (inside cup_1 drawer_1)
    (on cup_2 table)
    (on cup_3 table)
    (on cylinder_1 table)
    (opened drawer_1)
  )
  (:goal (and
    (closed drawer_1)
    (on box_1 table)
  ))
)
