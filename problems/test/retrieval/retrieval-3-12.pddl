; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 3
; seed: 1
; index: 12
; redraws: 0
; scene: retrieval-3-12.scene.json
(define (problem retrieval-3-12)
  (:domain kitchen)
  (:objects
    box_1 mesh_1 mesh_2 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking mesh_1 box_1)
    (blocking mesh_2 box_1)
    (container bin_1)
    (hand-empty)
    (on box_1 shelf_low)
    (on mesh_1 shelf_low)
    (on mesh_2 shelf_low)
  )
  (:goal (and
    (on box_1 table)
  ))
)
