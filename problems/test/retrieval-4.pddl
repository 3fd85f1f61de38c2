; Constrained retrieval: cup_1 is blocked by 4 object(s).
(define (problem retrieval-4-test)
  (:domain kitchen)
  (:objects
    cup_1 box_1 box_2 box_3 box_4 - movable
    shelf_low shelf_high table - fixed
  )
  (:init
    (blocking box_1 cup_1)
    (blocking box_2 cup_1)
    (blocking box_3 cup_1)
    (blocking box_4 cup_1)
    (hand-empty)
    (on box_1 shelf_low)
    (on box_2 shelf_low)
    (on box_3 shelf_low)
    (on box_4 shelf_low)
    (on cup_1 shelf_low)
  )
  (:goal (and
    (on cup_1 table)
  ))
)
