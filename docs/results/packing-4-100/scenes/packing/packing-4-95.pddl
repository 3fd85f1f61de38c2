; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: packing
; objects: 4
; seed: 1
; index: 95
; redraws: 0
; scene: packing-4-95.scene.json
(define (problem packing-4-95)
  (:domain kitchen)
  (:objects
    cup_1 box_1 cup_2 mesh_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (hand-empty)
    (on box_1 table)
    (on cup_1 table)
    (on cup_2 table)
    (on mesh_1 table)
  )
  (:goal (and
    (on box_1 shelf_low)
    (on cup_1 shelf_low)
    (on cup_2 shelf_low)
    (on mesh_1 shelf_low)
  ))
)
