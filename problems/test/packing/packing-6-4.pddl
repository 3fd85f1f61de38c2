; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: packing
; objects: 6
; seed: 1
; index: 4
; redraws: 1
; scene: packing-6-4.scene.json
(define (problem packing-6-4)
  (:domain kitchen)
  (:objects
    box_1 mug_1 cylinder_1 cylinder_2 mesh_1 box_2 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (hand-empty)
    (on box_1 table)
    (on box_2 table)
    (on cylinder_1 table)
    (on cylinder_2 table)
    (on mesh_1 table)
    (on mug_1 table)
  )
  (:goal (and
    (on box_1 shelf_low)
    (on box_2 shelf_low)
    (on cylinder_1 shelf_low)
    (on cylinder_2 shelf_low)
    (on mesh_1 shelf_low)
    (on mug_1 shelf_low)
  ))
)
