; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: multi-retrieval
; objects: 5
; seed: 1
; index: 15
; redraws: 0
; scene: multi-retrieval-5-15.scene.json
(define (problem multi-retrieval-5-15)
  (:domain kitchen)
  (:objects
    bowl_1 cylinder_1 cup_1 mesh_1 mesh_2 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking bowl_1 cylinder_1)
    (blocking bowl_1 mesh_1)
    (blocking cup_1 cylinder_1)
    (blocking cup_1 mesh_1)
    (blocking cylinder_1 mesh_1)
    (blocking mesh_2 cylinder_1)
    (blocking mesh_2 mesh_1)
    (container bin_1)
    (container bowl_1)
    (hand-empty)
    (inside cylinder_1 bowl_1)
    (on bowl_1 shelf_low)
    (on cup_1 shelf_low)
    (on mesh_1 shelf_low)
    (on mesh_2 shelf_low)
  )
  (:goal (and
    (on cylinder_1 table)
  ))
)
