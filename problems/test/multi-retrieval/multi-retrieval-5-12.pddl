; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: multi-retrieval
; objects: 5
; seed: 1
; index: 12
; redraws: 0
; scene: multi-retrieval-5-12.scene.json
(define (problem multi-retrieval-5-12)
  (:domain kitchen)
  (:objects
    bowl_1 box_1 box_2 mug_1 mug_2 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking bowl_1 box_1)
    (blocking bowl_1 box_2)
    (blocking bowl_1 mug_2)
    (blocking box_1 box_2)
    (blocking box_1 mug_2)
    (blocking mug_1 bowl_1)
    (blocking mug_1 box_1)
    (blocking mug_1 box_2)
    (blocking mug_1 mug_2)
    (container bin_1)
    (container bowl_1)
    (hand-empty)
    (inside box_1 bowl_1)
    (on bowl_1 shelf_low)
    (on box_2 shelf_low)
    (on mug_1 shelf_low)
    (on mug_2 shelf_low)
  )
  (:goal (and
    (on box_1 table)
  ))
)
