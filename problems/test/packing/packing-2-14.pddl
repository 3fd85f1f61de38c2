; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: packing
; objects: 2
; seed: 1
; index: 14
; redraws: 1
; scene: packing-2-14.scene.json
(define (problem packing-2-14)
  (:domain kitchen)
  (:objects
    cup_1 mug_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (hand-empty)
    (on cup_1 table)
    (on mug_1 table)
  )
  (:goal (and
    (on cup_1 shelf_low)
    (on mug_1 shelf_low)
  ))
)
