; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 4
; seed: 0
; index: 0
; redraws: 1
; scene: retrieval-4-0.scene.json
(define (problem retrieval-4-0)
  (:domain kitchen)
  (:objects
    mug_1 cup_1 cylinder_1 cylinder_2 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking cup_1 mug_1)
    (blocking cylinder_1 mug_1)
    (blocking cylinder_2 mug_1)
    (container bin_1)
    (hand-empty)
    (on cup_1 shelf_low)
    (on cylinder_1 shelf_low)
    (on cylinder_2 shelf_low)
    (on mug_1 shelf_low)
  )
  (:goal (and
    (on mug_1 table)
  ))
)
