; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: multi-retrieval
; objects: 2
; seed: 1
; index: 7
; redraws: 0
; scene: multi-retrieval-2-7.scene.json
(define (problem multi-retrieval-2-7)
  (:domain kitchen)
  (:objects
    bowl_1 cup_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking bowl_1 cup_1)
    (container bin_1)
    (container bowl_1)
    (hand-empty)
    (inside cup_1 bowl_1)
    (on bowl_1 shelf_low)
  )
  (:goal (and
    (on cup_1 table)
  ))
)
