; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: packing
; objects: 4
; seed: 1
; index: 38
; redraws: 0
; scene: packing-4-38.scene.json
(define (problem packing-4-38)
  (:domain kitchen)
  (:objects
    cup_1 mug_1 cup_2 mug_2 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (hand-empty)
    (on cup_1 table)
    (on cup_2 table)
    (on mug_1 table)
    (on mug_2 table)
  )
  (:goal (and
    (on cup_1 shelf_low)
    (on cup_2 shelf_low)
    (on mug_1 shelf_low)
    (on mug_2 shelf_low)
  ))
)
