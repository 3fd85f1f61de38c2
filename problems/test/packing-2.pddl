; Constrained packing: put 2 object(s) on the low cupboard shelf.
(define (problem packing-2-test)
  (:domain kitchen)
  (:objects
    cup_1 box_1 - movable
    shelf_low shelf_high table - fixed
  )
  (:init
    (hand-empty)
    (on box_1 table)
    (on cup_1 table)
  )
  (:goal (and
    (on box_1 shelf_low)
    (on cup_1 shelf_low)
  ))
)
