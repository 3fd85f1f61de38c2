; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: retrieval
; objects: 4
; seed: 1
; index: 18
; redraws: 0
; scene: retrieval-4-18.scene.json
(define (problem retrieval-4-18)
  (:domain kitchen)
  (:objects
    box_1 mesh_1 cylinder_1 cup_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking cup_1 box_1)
    (blocking cylinder_1 box_1)
    (blocking cylinder_1 cup_1)
    (blocking cylinder_1 mesh_1)
    (blocking mesh_1 box_1)
    (container bin_1)
    (hand-empty)
    (on box_1 shelf_low)
    (on cup_1 shelf_low)
    (on cylinder_1 shelf_low)
    (on mesh_1 shelf_low)
  )
  (:goal (and
    (on box_1 table)
  ))
)
