; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: multi-retrieval
; objects: 5
; seed: 0
; index: 1
; redraws: 1
; scene: multi-retrieval-5-1.scene.json
(define (problem multi-retrieval-5-1)
  (:domain kitchen)
  (:objects
    bowl_1 cup_1 cup_2 box_1 cup_3 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking bowl_1 cup_1)
    (blocking bowl_1 cup_2)
    (blocking box_1 cup_2)
    (blocking box_1 cup_3)
    (blocking cup_1 cup_2)
    (blocking cup_1 cup_3)
    (blocking cup_3 cup_2)
    (container bin_1)
    (container bowl_1)
    (hand-empty)
    (inside cup_1 bowl_1)
    (on bowl_1 shelf_low)
    (on box_1 shelf_low)
    (on cup_2 shelf_low)
    (on cup_3 shelf_low)
  )
  (:goal (and
    (on cup_1 table)
  ))
)
