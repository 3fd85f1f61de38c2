; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: multi-retrieval
; objects: 5
; seed: 1
; index: 16
; redraws: 1
; scene: multi-retrieval-5-16.scene.json
(define (problem multi-retrieval-5-16)
  (:domain kitchen)
  (:objects
    bowl_1 cylinder_1 cylinder_2 box_1 box_2 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking bowl_1 cylinder_1)
    (blocking box_1 bowl_1)
    (blocking box_1 box_2)
    (blocking box_1 cylinder_1)
    (blocking box_1 cylinder_2)
    (blocking box_2 cylinder_1)
    (blocking box_2 cylinder_2)
    (blocking cylinder_1 cylinder_2)
    (container bin_1)
    (container bowl_1)
    (hand-empty)
    (inside cylinder_1 bowl_1)
    (on bowl_1 shelf_low)
    (on box_1 shelf_low)
    (on box_2 shelf_low)
    (on cylinder_2 shelf_low)
  )
  (:goal (and
    (on cylinder_1 table)
  ))
)
