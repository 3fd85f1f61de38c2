; Constrained packing: put 1 object(s) on the low cupboard shelf.
(define (problem packing-1-test)
  (:domain kitchen)
  (:objects
    cup_1 - movable
    shelf_low shelf_high table - fixed
  )
  (:init
    (hand-empty)
    (on cup_1 table)
  )
  (:goal (and
    (on cup_1 shelf_low)
  ))
)
