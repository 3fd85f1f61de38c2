; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 5
; seed: 0
; index: 1
; redraws: 10
; scene: retrieval-5-1.scene.json
(define (problem retrieval-5-1)
  (:domain kitchen)
  (:objects
    cup_1 cylinder_1 box_1 cup_2 box_2 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking box_1 box_2)
    (blocking box_1 cup_1)
    (blocking box_2 cup_1)
    (blocking cup_2 box_1)
    (blocking cup_2 box_2)
    (blocking cup_2 cup_1)
    (blocking cup_2 cylinder_1)
    (blocking cylinder_1 box_1)
    (blocking cylinder_1 box_2)
    (blocking cylinder_1 cup_1)
    (container bin_1)
    (hand-empty)
    (on box_1 shelf_low)
    (on box_2 shelf_low)
    (on cup_1 shelf_low)
    (on cup_2 shelf_low)
    (on cylinder_1 shelf_low)
  )
  (:goal (and
    (on cup_1 table)
  ))
)
