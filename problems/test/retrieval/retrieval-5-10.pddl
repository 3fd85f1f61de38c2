; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 5
; seed: 1
; index: 10
; redraws: 1
; scene: retrieval-5-10.scene.json
(define (problem retrieval-5-10)
  (:domain kitchen)
  (:objects
    cup_1 box_1 mesh_1 cup_2 box_2 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking box_1 cup_1)
    (blocking box_2 box_1)
    (blocking box_2 cup_1)
    (blocking box_2 cup_2)
    (blocking cup_2 cup_1)
    (blocking mesh_1 box_1)
    (blocking mesh_1 cup_1)
    (blocking mesh_1 cup_2)
    (container bin_1)
    (hand-empty)
    (on box_1 shelf_low)
    (on box_2 shelf_low)
    (on cup_1 shelf_low)
    (on cup_2 shelf_low)
    (on mesh_1 shelf_low)
  )
  (:goal (and
    (on cup_1 table)
  ))
)
