; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: packing
; objects: 4
; seed: 1
; index: 77
; redraws: 0
; scene: packing-4-77.scene.json
(define (problem packing-4-77)
  (:domain kitchen)
  (:objects
    cup_1 mesh_1 cylinder_1 mug_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (hand-empty)
    (on cup_1 table)
    (on cylinder_1 table)
    (on mesh_1 table)
    (on mug_1 table)
  )
  (:goal (and
    (on cup_1 shelf_low)
    (on cylinder_1 shelf_low)
    (on mesh_1 shelf_low)
    (on mug_1 shelf_low)
  ))
)
