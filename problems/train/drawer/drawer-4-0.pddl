; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: drawer
; objects: 4
; seed: 0
; index: 0
; redraws: 0
; scene: drawer-4-0.scene.json
(define (problem drawer-4-0)
  (:domain kitchen)
  (:objects
    box_1 box_2 cylinder_1 cup_1 - movable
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
    (on cup_1 table)
    (on cylinder_1 table)
  )
  (:goal (and
    (closed drawer_1)
    (on box_1 table)
  ))
)
