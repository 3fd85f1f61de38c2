; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: packing
; objects: 5
; seed: 1
; index: 16
; redraws: 1
; scene: packing-5-16.scene.json
(define (problem packing-5-16)
  (:domain kitchen)
  (:objects
    mesh_1 mug_1 mug_2 mug_3 cup_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (hand-empty)
    (on cup_1 table)
    (on mesh_1 table)
    (on mug_1 table)
    (on mug_2 table)
    (on mug_3 table)
  )
  (:goal (and
    (on cup_1 shelf_low)
    (on mesh_1 shelf_low)
    (on mug_1 shelf_low)
    (on mug_2 shelf_low)
    (on mug_3 shelf_low)
  ))
)
