; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: packing
; objects: 5
; seed: 1
; index: 1
; redraws: 2
; scene: packing-5-1.scene.json
(define (problem packing-5-1)
  (:domain kitchen)
  (:objects
    mesh_1 cylinder_1 cup_1 cup_2 cup_3 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (hand-empty)
    (on cup_1 table)
    (on cup_2 table)
    (on cup_3 table)
    (on cylinder_1 table)
    (on mesh_1 table)
  )
  (:goal (and
    (on cup_1 shelf_low)
    (on cup_2 shelf_low)
    (on cup_3 shelf_low)
    (on cylinder_1 shelf_low)
    (on mesh_1 shelf_low)
  ))
)
