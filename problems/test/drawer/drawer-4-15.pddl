; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: drawer
; objects: 4
; seed: 1
; index: 15
; redraws: 1
; scene: drawer-4-15.scene.json
(define (problem drawer-4-15)
  (:domain kitchen)
  (:objects
    cup_1 mesh_1 cylinder_1 cup_2 - movable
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
    (inside mesh_1 drawer_1)
    (on cup_2 table)
  )
  (:goal (and
    (closed drawer_1)
    (on cup_1 table)
  ))
)
