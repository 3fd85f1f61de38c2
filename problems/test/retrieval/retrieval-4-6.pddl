; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 4
; seed: 1
; index: 6
; redraws: 2
; scene: retrieval-4-6.scene.json
(define (problem retrieval-4-6)
  (:domain kitchen)
  (:objects
    box_1 mug_1 mug_2 mug_3 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking mug_1 box_1)
    (blocking mug_2 box_1)
    (blocking mug_2 mug_1)
    (blocking mug_3 box_1)
    (container bin_1)
    (hand-empty)
    (on box_1 shelf_low)
    (on mug_1 shelf_low)
    (on mug_2 shelf_low)
    (on mug_3 shelf_low)
  )
  (:goal (and
    (on box_1 table)
  ))
)
