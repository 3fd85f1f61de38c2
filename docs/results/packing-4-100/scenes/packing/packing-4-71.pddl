; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: packing
; objects: 4
; seed: 1
; index: 71
; redraws: 0
; scene: packing-4-71.scene.json
(define (problem packing-4-71)
  (:domain kitchen)
  (:objects
    cup_1 cup_2 cup_3 cup_4 - movable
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
  )
  (:goal (and
    (on cup_1 shelf_low)
    (on cup_2 shelf_low)
    (on cup_3 shelf_low)
    (on cup_4 shelf_low)
  ))
)
