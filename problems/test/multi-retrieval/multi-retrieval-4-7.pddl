; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: multi-retrieval
; objects: 4
; seed: 1
; index: 7
; redraws: 1
; scene: multi-retrieval-4-7.scene.json
(define (problem multi-retrieval-4-7)
  (:domain kitchen)
  (:objects
    bowl_1 box_1 cylinder_1 cylinder_2 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking bowl_1 box_1)
    (blocking bowl_1 cylinder_2)
    (blocking box_1 cylinder_2)
    (blocking cylinder_1 cylinder_2)
    (container bin_1)
    (container bowl_1)
    (hand-empty)
    (inside box_1 bowl_1)
    (on bowl_1 shelf_low)
    (on cylinder_1 shelf_low)
    (on cylinder_2 shelf_low)
  )
  (:goal (and
    (on box_1 table)
  ))
)
