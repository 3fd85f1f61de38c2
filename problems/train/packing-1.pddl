; Constrained packing: put 1 object(s) on the low cupboard shelf.
(define (problem packing-1-train)
  (:domain kitchen)
  (:objects
    box_1 - movable
    shelf_low shelf_high table - fixed
  )
  (:init
    (hand-empty)
    (on box_1 table)
  )
  (:goal (and
    (on box_1 shelf_low)
  ))
)
