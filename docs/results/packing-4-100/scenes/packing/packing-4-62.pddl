; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: packing
; objects: 4
; seed: 1
; index: 62
; redraws: 0
; scene: packing-4-62.scene.json
(define (problem packing-4-62)
  (:domain kitchen)
  (:objects
    box_1 box_2 cylinder_1 cylinder_2 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (hand-empty)
    (on box_1 table)
    (on box_2 table)
    (on cylinder_1 table)
    (on cylinder_2 table)
  )
  (:goal (and
    (on box_1 shelf_low)
    (on box_2 shelf_low)
    (on cylinder_1 shelf_low)
    (on cylinder_2 shelf_low)
  ))
)
