; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: packing
; objects: 4
; seed: 1
; index: 82
; redraws: 1
; scene: packing-4-82.scene.json
(define (problem packing-4-82)
  (:domain kitchen)
  (:objects
    box_1 cylinder_1 cylinder_2 cylinder_3 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (hand-empty)
    (on box_1 table)
    (on cylinder_1 table)
    (on cylinder_2 table)
    (on cylinder_3 table)
  )
  (:goal (and
    (on box_1 shelf_low)
    (on cylinder_1 shelf_low)
    (on cylinder_2 shelf_low)
    (on cylinder_3 shelf_low)
  ))
)
