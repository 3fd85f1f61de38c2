; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 4
; seed: 1
; index: 16
; redraws: 1
; scene: retrieval-4-16.scene.json
(define (problem retrieval-4-16)
  (:domain kitchen)
  (:objects
    mesh_1 mug_1 mug_2 cylinder_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking cylinder_1 mesh_1)
    (blocking cylinder_1 mug_1)
    (blocking mug_1 mesh_1)
    (blocking mug_2 mesh_1)
    (container bin_1)
    (hand-empty)
    (on cylinder_1 shelf_low)
    (on mesh_1 shelf_low)
    (on mug_1 shelf_low)
    (on mug_2 shelf_low)
  )
  (:goal (and
    (on mesh_1 table)
  ))
)
