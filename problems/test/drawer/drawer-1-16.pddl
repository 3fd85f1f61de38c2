; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: drawer
; objects: 1
; seed: 1
; index: 16
; redraws: 2
; scene: drawer-1-16.scene.json
(define (problem drawer-1-16)
  (:domain kitchen)
  (:objects
    cylinder_1 - movable
    drawer_1 - drawer
    table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (container drawer_1)
    (hand-empty)
    (inside cylinder_1 drawer_1)
    (opened drawer_1)
  )
  (:goal (and
    (closed drawer_1)
    (on cylinder_1 table)
  ))
)
