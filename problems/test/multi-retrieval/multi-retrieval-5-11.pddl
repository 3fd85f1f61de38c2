; p2p_tamp benchmark problem (p2p_tamp.data.problems); init from the scene's geometry
; family: multi-retrieval
; objects: 5
; seed: 1
; index: 11
; redraws: 2
; scene: multi-retrieval-5-11.scene.json
(define (problem multi-retrieval-5-11)
  (:domain kitchen)
  (:objects
    bowl_1 box_1 cup_1 cup_2 mesh_1 - movable
    shelf_low shelf_high table - fixed
    bin_1 - bin
  )
  (:init
    (blocking bowl_1 box_1)
    (blocking cup_1 bowl_1)
    (blocking cup_1 box_1)
    (blocking cup_1 cup_2)
    (blocking cup_1 mesh_1)
    (blocking cup_2 bowl_1)
    (blocking cup_2 box_1)
    (blocking cup_2 mesh_1)
    (container bin_1)
    (container bowl_1)
    (hand-empty)
    (inside box_1 bowl_1)
    (on bowl_1 shelf_low)
    (on cup_1 shelf_low)
    (on cup_2 shelf_low)
    (on mesh_1 shelf_low)
  )
  (:goal (and
    (on box_1 table)
  ))
)
