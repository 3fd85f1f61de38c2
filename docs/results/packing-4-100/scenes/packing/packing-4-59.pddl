; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: packing
; objects: 4
; seed: 1
; index: 59
; redraws: 0
; scene: packing-4-59.scene.json
(define (problem packing-4-59)
  (:domain kitchen)
  (:objects
    cylinder_1 mug_1 mug_2 mug_3 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (hand-empty)
    (on cylinder_1 table)
    (on mug_1 table)
    (on mug_2 table)
    (on mug_3 table)
  )
  (:goal (and
    (on cylinder_1 shelf_low)
    (on mug_1 shelf_low)
    (on mug_2 shelf_low)
    (on mug_3 shelf_low)
  ))
)
