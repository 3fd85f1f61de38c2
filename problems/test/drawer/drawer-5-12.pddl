; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: drawer
; objects: 5
; seed: 1
; index: 12
; redraws: 1
; scene: drawer-5-12.scene.json
(define (problem drawer-5-12)
  (:domain kitchen)
  (:objects
    cylinder_1 cylinder_2 cup_1 cylinder_3 box_1 - movable
    drawer_1 - drawer
    table - fixed
    bin_1 - bin
  )
  (:init
    (closed drawer_1)
    (container bin_1)
    (container drawer_1)
    (hand-empty)
    (inside cylinder_1 drawer_1)
    (on box_1 table)
    (on cup_1 table)
    (on cylinder_2 table)
    (on cylinder_3 table)
  )
  (:goal (and
    (closed drawer_1)
    (on cylinder_1 table)
  ))
)
