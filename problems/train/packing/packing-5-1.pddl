; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: packing
; objects: 5
; seed: 0
; index: 1
; redraws: 1
; scene: packing-5-1.scene.json
(define (problem packing-5-1)
  (:domain kitchen)
  (:objects
    box_1 cup_1 box_2 box_3 cup_2 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (hand-empty)
    (on box_1 table)
    (on box_2 table)
    (on box_3 table)
    (on cup_1 table)
    (on cup_2 table)
  )
  (:goal (and
    (on box_1 shelf_low)
    (on box_2 shelf_low)
    (on box_3 shelf_low)
    (on cup_1 shelf_low)
    (on cup_2 shelf_low)
  ))
)
