; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: drawer
; objects: 3
; seed: 1
; index: 2
; redraws: 1
; scene: drawer-3-2.scene.json
(define (problem drawer-3-2)
  (:domain kitchen)
  (:objects
    cup_1 cup_2 cup_3 - movable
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
    (on cup_2 table)
    (on cup_3 table)
  )
  (:goal (and
    (closed drawer_1)
    (on cup_1 table)
  ))
)
