; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 2
; seed: 1
; index: 16
; redraws: 0
; scene: retrieval-2-16.scene.json
(define (problem retrieval-2-16)
  (:domain kitchen)
  (:objects
    box_1 box_2 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking box_2 box_1)
    (container bin_1)
    (hand-empty)
    (on box_1 shelf_low)
    (on box_2 shelf_low)
  )
  (:goal (and
    (on box_1 table)
  ))
)
