; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 4
; seed: 1
; index: 7
; redraws: 0
; scene: retrieval-4-7.scene.json
(define (problem retrieval-4-7)
  (:domain kitchen)
  (:objects
    mug_1 cup_1 cup_2 cup_3 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking cup_1 cup_3)
    (blocking cup_1 mug_1)
    (blocking cup_2 cup_3)
    (blocking cup_2 mug_1)
    (blocking cup_3 mug_1)
    (container bin_1)
    (hand-empty)
    (on cup_1 shelf_low)
    (on cup_2 shelf_low)
    (on cup_3 shelf_low)
    (on mug_1 shelf_low)
  )
  (:goal (and
    (on mug_1 table)
  ))
)
