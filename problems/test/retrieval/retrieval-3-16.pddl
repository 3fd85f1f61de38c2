; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 3
; seed: 1
; index: 16
; redraws: 1
; scene: retrieval-3-16.scene.json
(define (problem retrieval-3-16)
  (:domain kitchen)
  (:objects
    mug_1 cylinder_1 cup_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking cup_1 mug_1)
    (blocking cylinder_1 mug_1)
    (container bin_1)
    (hand-empty)
    (on cup_1 shelf_low)
    (on cylinder_1 shelf_low)
    (on mug_1 shelf_low)
  )
  (:goal (and
    (on mug_1 table)
  ))
)
