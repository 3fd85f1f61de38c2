; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: packing
; objects: 3
; seed: 0
; index: 1
; redraws: 1
; scene: packing-3-1.scene.json
(define (problem packing-3-1)
  (:domain kitchen)
  (:objects
    mug_1 mug_2 mug_3 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (hand-empty)
    (on mug_1 table)
    (on mug_2 table)
    (on mug_3 table)
  )
  (:goal (and
    (on mug_1 shelf_low)
    (on mug_2 shelf_low)
    (on mug_3 shelf_low)
  ))
)
