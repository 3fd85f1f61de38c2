; Drawer retrieval: cup_1 is in drawer_1.
(define (problem drawer-0-test)
  (:domain kitchen)
  (:objects
    cup_1 - movable
    table - fixed
    drawer_1 - drawer
  )
  (:init
    (closed drawer_1)
    (container drawer_1)
    (hand-empty)
    (inside cup_1 drawer_1)
  )
  (:goal (and
    (closed drawer_1)
    (on cup_1 table)
  ))
)
