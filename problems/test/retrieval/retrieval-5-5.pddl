; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 5
; seed: 1
; index: 5
; redraws: 1
; scene: retrieval-5-5.scene.json
(define (problem retrieval-5-5)
  (:domain kitchen)
  (:objects
    box_1 cylinder_1 cup_1 mug_1 mug_2 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking cup_1 box_1)
    (blocking cylinder_1 box_1)
    (blocking mug_1 box_1)
    (blocking mug_1 cup_1)
    (blocking mug_1 cylinder_1)
    (blocking mug_2 box_1)
    (blocking mug_2 cup_1)
    (blocking mug_2 cylinder_1)
    (container bin_1)
    (hand-empty)
    (on box_1 shelf_low)
    (on cup_1 shelf_low)
    (on cylinder_1 shelf_low)
    (on mug_1 shelf_low)
    (on mug_2 shelf_low)
  )
  (:goal (and
    (on box_1 table)
  ))
)
