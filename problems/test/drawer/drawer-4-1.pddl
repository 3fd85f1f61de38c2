; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: drawer
; objects: 4
; seed: 1
; index: 1
; redraws: 1
; scene: drawer-4-1.scene.json
(define (problem drawer-4-1)
  (:domain kitchen)
  (:objects
    cup_1 cylinder_1 cup_2 box_1 - movable
    drawer_1 - drawer
    table - fixed
    bin_1 - bin
  )
  (:init
    (closed drawer_1)
    (container bin_1)
    (container drawer_1)
    (hand-empty)
    (inside cup_1 drawer_1)
    (inside cylinder_1 drawer_1)
    (on box_1 table)
    (on cup_2 table)
  )
  (:goal (and
    (closed drawer_1)
    (on cup_1 table)
  ))
)
