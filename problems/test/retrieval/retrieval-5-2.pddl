; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 5
; seed: 1
; index: 2
; redraws: 2
; scene: retrieval-5-2.scene.json
(define (problem retrieval-5-2)
  (:domain kitchen)
  (:objects
    box_1 box_2 box_3 mug_1 cylinder_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking box_2 box_1)
    (blocking box_2 box_3)
    (blocking box_2 cylinder_1)
    (blocking box_3 box_1)
    (blocking box_3 cylinder_1)
    (blocking cylinder_1 box_1)
    (blocking mug_1 box_1)
    (blocking mug_1 cylinder_1)
    (container bin_1)
    (hand-empty)
    (on box_1 shelf_low)
    (on box_2 shelf_low)
    (on box_3 shelf_low)
    (on cylinder_1 shelf_low)
    (on mug_1 shelf_low)
  )
  (:goal (and
    (on box_1 table)
  ))
)
