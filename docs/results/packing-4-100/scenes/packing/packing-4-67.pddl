; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: packing
; objects: 4
; seed: 1
; index: 67
; redraws: 1
; scene: packing-4-67.scene.json
(define (problem packing-4-67)
  (:domain kitchen)
  (:objects
    mug_1 box_1 mug_2 box_2 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (hand-empty)
    (on box_1 table)
    (on box_2 table)
    (on mug_1 table)
    (on mug_2 table)
  )
  (:goal (and
    (on box_1 shelf_low)
    (on box_2 shelf_low)
    (on mug_1 shelf_low)
    (on mug_2 shelf_low)
  ))
)
