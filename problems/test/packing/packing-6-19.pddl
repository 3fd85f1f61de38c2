; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: packing
; objects: 6
; seed: 1
; index: 19
; redraws: 1
; scene: packing-6-19.scene.json
(define (problem packing-6-19)
  (:domain kitchen)
  (:objects
    cup_1 cup_2 mug_1 cup_3 cup_4 cup_5 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (hand-empty)
    (on cup_1 table)
    (on cup_2 table)
    (on cup_3 table)
    (on cup_4 table)
    (on cup_5 table)
    (on mug_1 table)
  )
  (:goal (and
    (on cup_1 shelf_low)
    (on cup_2 shelf_low)
    (on cup_3 shelf_low)
    (on cup_4 shelf_low)
    (on cup_5 shelf_low)
    (on mug_1 shelf_low)
  ))
)
