; Constrained packing: put 3 object(s) on the low cupboard shelf.
(define (problem packing-3-test)
  (:domain kitchen)
  (:objects
    cup_1 box_1 box_2 - movable
    shelf_low shelf_high table - fixed
  )
  (:init
    (hand-empty)
    (on box_1 table)
    (on box_2 table)
    (on cup_1 table)
  )
  (:goal (and
    (on box_1 shelf_low)
    (on box_2 shelf_low)
    (on cup_1 shelf_low)
  ))
)
