; Constrained retrieval: cup_1 is blocked by 2 object(s).
(define (problem retrieval-2-train)
  (:domain kitchen)
  (:objects
    cup_1 box_1 box_2 - movable
    shelf_low shelf_high table - fixed
  )
  (:init
    (blocking box_1 box_2)
    (blocking box_1 cup_1)
    (blocking box_2 cup_1)
    (hand-empty)
    (on box_1 shelf_low)
    (on box_2 shelf_low)
    (on cup_1 shelf_low)
  )
  (:goal (and
    (on cup_1 table)
  ))
)
