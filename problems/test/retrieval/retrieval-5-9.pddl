; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 5
; seed: 1
; index: 9
; redraws: 0
; scene: retrieval-5-9.scene.json
(define (problem retrieval-5-9)
  (:domain kitchen)
  (:objects
    cylinder_1 cup_1 cup_2 mug_1 mug_2 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking cup_1 cup_2)
    (blocking cup_1 cylinder_1)
    (blocking cup_1 mug_1)
    (blocking cup_1 mug_2)
    (blocking cup_2 cylinder_1)
    (blocking mug_1 cylinder_1)
    (blocking mug_1 mug_2)
    (blocking mug_2 cylinder_1)
    (container bin_1)
    (hand-empty)
    (on cup_1 shelf_low)
    (on cup_2 shelf_low)
    (on cylinder_1 shelf_low)
    (on mug_1 shelf_low)
    (on mug_2 shelf_low)
  )
  (:goal (and
    (on cylinder_1 table)
  ))
)
