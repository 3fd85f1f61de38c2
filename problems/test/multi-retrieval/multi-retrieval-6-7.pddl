; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: multi-retrieval
; objects: 6
; seed: 1
; index: 7
; redraws: 0
; scene: multi-retrieval-6-7.scene.json
(define (problem multi-retrieval-6-7)
  (:domain kitchen)
  (:objects
    bowl_1 cup_1 mug_1 cup_2 mug_2 box_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking bowl_1 cup_1)
    (blocking mug_1 bowl_1)
    (blocking mug_1 box_1)
    (blocking mug_1 cup_1)
    (blocking mug_1 cup_2)
    (blocking mug_2 bowl_1)
    (blocking mug_2 box_1)
    (blocking mug_2 cup_1)
    (blocking mug_2 cup_2)
    (container bin_1)
    (container bowl_1)
    (hand-empty)
    (inside cup_1 bowl_1)
    (on bowl_1 shelf_low)
    (on box_1 shelf_low)
    (on cup_2 shelf_low)
    (on mug_1 shelf_low)
    (on mug_2 shelf_low)
  )
  (:goal (and
    (on cup_1 table)
  ))
)
