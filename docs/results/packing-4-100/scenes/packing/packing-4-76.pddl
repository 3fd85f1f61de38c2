; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: packing
; objects: 4
; seed: 1
; index: 76
; redraws: 1
; scene: packing-4-76.scene.json
(define (problem packing-4-76)
  (:domain kitchen)
  (:objects
    cylinder_1 mesh_1 mug_1 mesh_2 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (hand-empty)
    (on cylinder_1 table)
    (on mesh_1 table)
    (on mesh_2 table)
    (on mug_1 table)
  )
  (:goal (and
    (on cylinder_1 shelf_low)
    (on mesh_1 shelf_low)
    (on mesh_2 shelf_low)
    (on mug_1 shelf_low)
  ))
)
