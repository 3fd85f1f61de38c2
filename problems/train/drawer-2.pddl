; Drawer occluded retrieval: cup_1 is in drawer_1.
(define (problem drawer-2-train)
  (:domain kitchen)
  (:objects
    cup_1 box_1 box_2 - movable
    table - fixed
    drawer_1 - drawer
  )
  (:init
    (blocking box_1 cup_1)
    (blocking box_2 cup_1)
    (closed drawer_1)
    (container drawer_1)
    (hand-empty)
    (inside box_1 drawer_1)
    (inside box_2 drawer_1)
    (inside cup_1 drawer_1)
  )
  (:goal (and
    (closed drawer_1)
    (on cup_1 table)
  ))
)
