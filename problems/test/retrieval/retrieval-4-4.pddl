; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 4
; seed: 1
; index: 4
; redraws: 1
; scene: retrieval-4-4.scene.json
(define (problem retrieval-4-4)
  (:domain kitchen)
  (:objects
    cylinder_1 box_1 cylinder_2 mesh_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking box_1 cylinder_1)
    (blocking box_1 cylinder_2)
    (blocking box_1 mesh_1)
    (blocking cylinder_2 cylinder_1)
    (blocking mesh_1 cylinder_1)
    (container bin_1)
    (hand-empty)
    (on box_1 shelf_low)
    (on cylinder_1 shelf_low)
    (on cylinder_2 shelf_low)
    (on mesh_1 shelf_low)
  )
  (:goal (and
    (on cylinder_1 table)
  ))
)
