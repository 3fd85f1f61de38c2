; Multi-object retrieval: cup_1 is inside bowl_1 in the cupboard.
(define (problem multi-retrieval-2-train)
  (:domain kitchen)
  (:objects
    cup_1 bowl_1 box_1 box_2 - movable
    shelf_low shelf_high table - fixed
  )
  (:init
    (blocking bowl_1 cup_1)
    (blocking box_1 bowl_1)
    (blocking box_2 bowl_1)
    (container bowl_1)
    (hand-empty)
    (inside cup_1 bowl_1)
    (on bowl_1 shelf_low)
    (on box_1 shelf_low)
    (on box_2 shelf_low)
  )
  (:goal (and
    (on cup_1 table)
  ))
)
