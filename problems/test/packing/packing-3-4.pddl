; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: packing
; objects: 3
; seed: 1
; index: 4
; redraws: 0
; scene: packing-3-4.scene.json
(define (problem packing-3-4)
  (:domain kitchen)
  (:objects
    cylinder_1 cylinder_2 box_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (hand-empty)
    (on box_1 table)
    (on cylinder_1 table)
    (on cylinder_2 table)
  )
  (:goal (and
    (on box_1 shelf_low)
    (on cylinder_1 shelf_low)
    (on cylinder_2 shelf_low)
  ))
)
