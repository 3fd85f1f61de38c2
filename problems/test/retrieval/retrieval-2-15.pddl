; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 2
; seed: 1
; index: 15
; redraws: 0
; scene: retrieval-2-15.scene.json
(define (problem retrieval-2-15)
  (:domain kitchen)
  (:objects
    mug_1 mug_2 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking mug_2 mug_1)
    (container bin_1)
    (hand-empty)
    (on mug_1 shelf_low)
    (on mug_2 shelf_low)
  )
  (:goal (and
    (on mug_1 table)
  ))
)
