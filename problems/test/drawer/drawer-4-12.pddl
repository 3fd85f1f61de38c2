; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: drawer
; objects: 4
; seed: 1
; index: 12
; redraws: 0
; scene: drawer-4-12.scene.json
(define (problem drawer-4-12)
  (:domain kitchen)
  (:objects
    cup_1 mesh_1 cup_2 mesh_2 - movable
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
    (inside cup_2 drawer_1)
    (inside mesh_1 drawer_1)
    (on mesh_2 table)
  )
  (:goal (and
    (closed drawer_1)
    (on cup_1 table)
  ))
)
