; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: multi-retrieval
; objects: 6
; seed: 1
; index: 6
; redraws: 2
; scene: multi-retrieval-6-6.scene.json
(define (problem multi-retrieval-6-6)
  (:domain kitchen)
  (:objects
    bowl_1 cylinder_1 cup_1 mesh_1 cup_2 cup_3 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking bowl_1 cup_1)
    (blocking bowl_1 cup_3)
    (blocking bowl_1 cylinder_1)
    (blocking cup_2 cup_1)
    (blocking cup_2 cup_3)
    (blocking cylinder_1 cup_1)
    (blocking cylinder_1 cup_3)
    (blocking mesh_1 bowl_1)
    (blocking mesh_1 cup_1)
    (blocking mesh_1 cup_2)
    (blocking mesh_1 cup_3)
    (blocking mesh_1 cylinder_1)
    (container bin_1)
    (container bowl_1)
    (hand-empty)
    (inside cylinder_1 bowl_1)
    (on bowl_1 shelf_low)
    (on cup_1 shelf_low)
    (on cup_2 shelf_low)
    (on cup_3 shelf_low)
    (on mesh_1 shelf_low)
  )
  (:goal (and
    (on cylinder_1 table)
  ))
)
