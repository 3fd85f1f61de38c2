; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 5
; seed: 1
; index: 3
; redraws: 2
; scene: retrieval-5-3.scene.json
(define (problem retrieval-5-3)
  (:domain kitchen)
  (:objects
    mug_1 cup_1 box_1 cup_2 mug_2 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking box_1 mug_1)
    (blocking cup_1 box_1)
    (blocking cup_1 mug_1)
    (blocking cup_1 mug_2)
    (blocking cup_2 box_1)
    (blocking cup_2 mug_1)
    (blocking cup_2 mug_2)
    (blocking mug_2 mug_1)
    (container bin_1)
    (hand-empty)
    (on box_1 shelf_low)
    (on cup_1 shelf_low)
    (on cup_2 shelf_low)
    (on mug_1 shelf_low)
    (on mug_2 shelf_low)
  )
  (:goal (and
    (on mug_1 table)
  ))
)
