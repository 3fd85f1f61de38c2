; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 5
; seed: 1
; index: 17
; redraws: 1
; scene: retrieval-5-17.scene.json
(define (problem retrieval-5-17)
  (:domain kitchen)
  (:objects
    mug_1 mesh_1 cup_1 cup_2 box_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking box_1 mug_1)
    (blocking cup_1 mug_1)
    (blocking cup_2 box_1)
    (blocking cup_2 cup_1)
    (blocking cup_2 mesh_1)
    (blocking cup_2 mug_1)
    (blocking mesh_1 cup_1)
    (blocking mesh_1 mug_1)
    (container bin_1)
    (hand-empty)
    (on box_1 shelf_low)
    (on cup_1 shelf_low)
    (on cup_2 shelf_low)
    (on mesh_1 shelf_low)
    (on mug_1 shelf_low)
  )
  (:goal (and
    (on mug_1 table)
  ))
)
