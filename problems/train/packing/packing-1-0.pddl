; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: packing
; objects: 1
; seed: 0
; index: 0
; redraws: 1
; scene: packing-1-0.scene.json
(define (problem packing-1-0)
  (:domain kitchen)
  (:objects
    cup_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (hand-empty)
    (on cup_1 table)
  )
  (:goal (and
    (on cup_1 shelf_low)
  ))
)
