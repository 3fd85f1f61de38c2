; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: packing
; objects: 1
; seed: 1
; index: 17
; redraws: 0
; scene: packing-1-17.scene.json
(define (problem packing-1-17)
  (:domain kitchen)
  (:objects
    mug_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (hand-empty)
    (on mug_1 table)
  )
  (:goal (and
    (on mug_1 shelf_low)
  ))
)
