; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 3
; seed: 1
; index: 7
; redraws: 2
; scene: retrieval-3-7.scene.json
(define (problem retrieval-3-7)
  (:domain kitchen)
  (:objects
    mesh_1 mesh_2 mug_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking mesh_2 mesh_1)
    (blocking mug_1 mesh_1)
    (container bin_1)
    (hand-empty)
    (on mesh_1 shelf_low)
    (on mesh_2 shelf_low)
    (on mug_1 shelf_low)
  )
  (:goal (and
    (on mesh_1 table)
  ))
)
