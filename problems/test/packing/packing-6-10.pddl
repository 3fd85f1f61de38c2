; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: packing
; objects: 6
; seed: 1
; index: 10
; redraws: 2
; scene: packing-6-10.scene.json
(define (problem packing-6-10)
  (:domain kitchen)
  (:objects
    cylinder_1 box_1 box_2 cylinder_2 mug_1 cylinder_3 - movable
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
    (on cylinder_3 table)
    (on mug_1 table)
  )
  (:goal (and
    (on box_1 shelf_low)
    (on box_2 shelf_low)
    (on cylinder_1 shelf_low)
    (on cylinder_2 shelf_low)
    (on cylinder_3 shelf_low)
    (on mug_1 shelf_low)
  ))
)
