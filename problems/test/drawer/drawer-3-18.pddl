; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: drawer
; objects: 3
; seed: 1
; index: 18
; redraws: 1
; scene: drawer-3-18.scene.json
(define (problem drawer-3-18)
  (:domain kitchen)
  (:objects
    box_1 cylinder_1 cylinder_2 - movable
    drawer_1 - drawer
    table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (container drawer_1)
    (hand-empty)
    (inside box_1 drawer_1)
    (on cylinder_1 table)
    (on cylinder_2 table)
    (opened drawer_1)
  )
  (:goal (and
    (closed drawer_1)
    (on box_1 table)
  ))
)
