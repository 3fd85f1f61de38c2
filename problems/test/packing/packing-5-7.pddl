; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: packing
; objects: 5
; seed: 1
; index: 7
; redraws: 1
; scene: packing-5-7.scene.json
(define (problem packing-5-7)
  (:domain kitchen)
  (:objects
    cup_1 cup_2 cup_3 mug_1 cylinder_1 - movable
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
    (on mug_1 table)
  )
  (:goal (and
    (on cup_1 shelf_low)
    (on cup_2 shelf_low)
    (on cup_3 shelf_low)
    (on cylinder_1 shelf_low)
    (on mug_1 shelf_low)
  ))
)
