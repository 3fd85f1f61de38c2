; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: packing
; objects: 6
; seed: 0
; index: 0
; redraws: 0
; scene: packing-6-0.scene.json
(define (problem packing-6-0)
  (:domain kitchen)
  (:objects
    cylinder_1 mesh_1 mesh_2 cup_1 mesh_3 mesh_4 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (hand-empty)
    (on cup_1 table)
    (on cylinder_1 table)
    (on mesh_1 table)
    (on mesh_2 table)
    (on mesh_3 table)
    (on mesh_4 table)
  )
  (:goal (and
    (on cup_1 shelf_low)
    (on cylinder_1 shelf_low)
    (on mesh_1 shelf_low)
    (on mesh_2 shelf_low)
    (on mesh_3 shelf_low)
    (on mesh_4 shelf_low)
  ))
)
