; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 3
; seed: 0
; index: 1
; redraws: 0
; scene: retrieval-3-1.scene.json
(define (problem retrieval-3-1)
  (:domain kitchen)
  (:objects
    box_1 box_2 mug_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking box_2 box_1)
    (blocking box_2 mug_1)
    (blocking mug_1 box_1)
    (container bin_1)
    (hand-empty)
    (on box_1 shelf_low)
    (on box_2 shelf_low)
    (on mug_1 shelf_low)
  )
  (:goal (and
    (on box_1 table)
  ))
)
