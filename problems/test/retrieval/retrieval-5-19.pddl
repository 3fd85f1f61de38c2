; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 5
; seed: 1
; index: 19
; redraws: 1
; scene: retrieval-5-19.scene.json
(define (problem retrieval-5-19)
  (:domain kitchen)
  (:objects
    cylinder_1 mug_1 cylinder_2 mesh_1 cup_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking cup_1 cylinder_1)
    (blocking cup_1 cylinder_2)
    (blocking cup_1 mug_1)
    (blocking cylinder_2 cylinder_1)
    (blocking mesh_1 cylinder_1)
    (blocking mesh_1 cylinder_2)
    (blocking mesh_1 mug_1)
    (blocking mug_1 cylinder_1)
    (container bin_1)
    (hand-empty)
    (on cup_1 shelf_low)
    (on cylinder_1 shelf_low)
    (on cylinder_2 shelf_low)
    (on mesh_1 shelf_low)
    (on mug_1 shelf_low)
  )
  (:goal (and
    (on cylinder_1 table)
  ))
)
