; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 3
; seed: 1
; index: 11
; redraws: 1
; scene: retrieval-3-11.scene.json
(define (problem retrieval-3-11)
  (:domain kitchen)
  (:objects
    cup_1 cup_2 box_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking box_1 cup_1)
    (blocking cup_2 box_1)
    (blocking cup_2 cup_1)
    (container bin_1)
    (hand-empty)
    (on box_1 shelf_low)
    (on cup_1 shelf_low)
    (on cup_2 shelf_low)
  )
  (:goal (and
    (on cup_1 table)
  ))
)
