; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: multi-retrieval
; objects: 4
; seed: 1
; index: 6
; redraws: 0
; scene: multi-retrieval-4-6.scene.json
(define (problem multi-retrieval-4-6)
  (:domain kitchen)
  (:objects
    bowl_1 box_1 cup_1 box_2 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking bowl_1 box_1)
    (blocking box_2 bowl_1)
    (blocking box_2 box_1)
    (blocking box_2 cup_1)
    (container bin_1)
    (container bowl_1)
    (hand-empty)
    (inside box_1 bowl_1)
    (on bowl_1 shelf_low)
    (on box_2 shelf_low)
    (on cup_1 shelf_low)
  )
  (:goal (and
    (on box_1 table)
  ))
)
