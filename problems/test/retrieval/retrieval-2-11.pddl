; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 2
; seed: 1
; index: 11
; redraws: 2
; scene: retrieval-2-11.scene.json
(define (problem retrieval-2-11)
  (:domain kitchen)
  (:objects
    box_1 cup_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking cup_1 box_1)
    (container bin_1)
    (hand-empty)
    (on box_1 shelf_low)
    (on cup_1 shelf_low)
  )
  (:goal (and
    (on box_1 table)
  ))
)
