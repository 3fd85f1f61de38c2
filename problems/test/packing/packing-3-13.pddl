; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: packing
; objects: 3
; seed: 1
; index: 13
; redraws: 1
; scene: packing-3-13.scene.json
(define (problem packing-3-13)
  (:domain kitchen)
  (:objects
    box_1 mug_1 cup_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (hand-empty)
    (on box_1 table)
    (on cup_1 table)
    (on mug_1 table)
  )
  (:goal (and
    (on box_1 shelf_low)
    (on cup_1 shelf_low)
    (on mug_1 shelf_low)
  ))
)
