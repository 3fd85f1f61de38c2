; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: packing
; objects: 4
; seed: 1
; index: 42
; redraws: 1
; scene: packing-4-42.scene.json
(define (problem packing-4-42)
  (:domain kitchen)
  (:objects
    cylinder_1 box_1 cylinder_2 mug_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (hand-empty)
    (on box_1 table)
    (on cylinder_1 table)
    (on cylinder_2 table)
    (on mug_1 table)
  )
  (:goal (and
    (on box_1 shelf_low)
    (on cylinder_1 shelf_low)
    (on cylinder_2 shelf_low)
    (on mug_1 shelf_low)
  ))
)
