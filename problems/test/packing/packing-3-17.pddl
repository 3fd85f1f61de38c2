; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: packing
; objects: 3
; seed: 1
; index: 17
; redraws: 0
; scene: packing-3-17.scene.json
(define (problem packing-3-17)
  (:domain kitchen)
  (:objects
    mesh_1 mesh_2 cup_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (hand-empty)
    (on cup_1 table)
    (on mesh_1 table)
    (on mesh_2 table)
  )
  (:goal (and
    (on cup_1 shelf_low)
    (on mesh_1 shelf_low)
    (on mesh_2 shelf_low)
  ))
)
