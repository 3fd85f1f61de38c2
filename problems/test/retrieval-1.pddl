; Constrained retrieval: cup_1 is blocked by 1 object(s).
(define (problem retrieval-1-test)
  (:domain kitchen)
  (:objects
    cup_1 box_1 - movable
    shelf_low shelf_high table - fixed
  )
  (:init
    (blocking box_1 cup_1)
    (hand-empty)
    (on box_1 shelf_low)
    (on cup_1 shelf_low)
  )
  (:goal (and
    (on cup_1 table)
  ))
)
