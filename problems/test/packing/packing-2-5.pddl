; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: packing
; objects: 2
; seed: 1
; index: 5
; redraws: 1
; scene: packing-2-5.scene.json
(define (problem packing-2-5)
  (:domain kitchen)
  (:objects
    box_1 cylinder_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (container bin_1)
    (hand-empty)
    (on box_1 table)
    (on cylinder_1 table)
  )
  (:goal (and
    (on box_1 shelf_low)
    (on cylinder_1 shelf_low)
  ))
)
