; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: packing
; objects: 4
; seed: 1
; index: 1
; redraws: 0
; scene: packing-4-1.scene.json
(define (problem packing-4-1)
  (:domain kitchen)
  (:objects
    mesh_1 mesh_2 mesh_3 mesh_4 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (hand-empty)
    (on mesh_1 table)
    (on mesh_2 table)
    (on mesh_3 table)
    (on mesh_4 table)
  )
  (:goal (and
    (on mesh_1 shelf_low)
    (on mesh_2 shelf_low)
    (on mesh_3 shelf_low)
    (on mesh_4 shelf_low)
  ))
)
