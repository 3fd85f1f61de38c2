; Drawer occluded retrieval: cup_1 is in drawer_1.
(define (problem drawer-1-bin-train)
  (:domain kitchen)
  (:objects
    cup_1 box_1 - movable
    table - fixed
    drawer_1 - drawer
    bin_1 - bin
  )
  (:init
    (blocking box_1 cup_1)
    (closed drawer_1)
    (container bin_1)
    (container drawer_1)
    (hand-empty)
    (inside box_1 drawer_1)
    (inside cup_1 drawer_1)
  )
  (:goal (and
    (closed drawer_1)
    (inside box_1 bin_1)
    (on cup_1 table)
  ))
)
