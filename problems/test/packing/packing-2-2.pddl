; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: packing
; objects: 2
; seed: 1
; index: 2
; redraws: 2
; scene: packing-2-2.scene.json
(define (problem packing-2-2)
  (:domain kitchen)
  (:objects
    box_1 mug_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (hand-empty)
    (on box_1 table)
    (on mug_1 table)
  )
  (:goal (and
    (on box_1 shelf_low)
    (on mug_1 shelf_low)
  ))
)
