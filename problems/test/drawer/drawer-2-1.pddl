; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: drawer
; objects: 2
; seed: 1
; index: 1
; redraws: 6
; scene: drawer-2-1.scene.json
(define (problem drawer-2-1)
  (:domain kitchen)
  (:objects
    box_1 cup_1 - movable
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
    (on cup_1 table)
  )
  (:goal (and
    (closed drawer_1)
    (on box_1 table)
  ))
)
