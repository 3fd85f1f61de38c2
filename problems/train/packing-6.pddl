; Constrained packing: put 6 object(s) on the low cupboard shelf.
(define (problem packing-6-train)
  (:domain kitchen)
  (:objects
    box_1 cup_1 cup_2 box_2 cup_3 box_3 - movable
    shelf_low shelf_high table - fixed
  )
  (:init
    (hand-empty)
    (on box_1 table)
    (on box_2 table)
    (on box_3 table)
    (on cup_1 table)
    (on cup_2 table)
    (on cup_3 table)
  )
  (:goal (and
    (on box_1 shelf_low)
    (on box_2 shelf_low)
    (on box_3 shelf_low)
    (on cup_1 shelf_low)
    (on cup_2 shelf_low)
    (on cup_3 shelf_low)
  ))
)
