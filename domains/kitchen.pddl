; Kitchen domain of Points2Plans (Huang et al. 2024): the predicate vocabulary of the paper's prompts
; (On, Inside, Blocking, Opened, Closed) plus what the actions need (holding, hand-empty, movable).
; (blocking ?a ?b): ?a blocks ?b, so ?b cannot be picked while ?a is where it is.
; (hidden ?a): no point cloud shows ?a, so it cannot be picked before something reveals it (opening
; the drawer it is in). The planner asserts it from perception; a benchmark :init never has it.
(define (domain kitchen)
  (:requirements :typing :negative-preconditions :disjunctive-preconditions
                 :existential-preconditions :universal-preconditions :conditional-effects
                 :equality)
  (:types
    movable fixed - object   ; movable objects vs environment parts (shelves, table, ground)
    drawer bin - fixed)
  (:predicates
    (on ?a - movable ?b - object)
    (inside ?a - movable ?b - object)
    (blocking ?a - movable ?b - movable)
    (opened ?d - object)   ; drawers only; typed object so Pick/Place can test any source
    (closed ?d - object)
    (container ?b - object)   ; placing into ?b gives inside, not on (drawers, bins, bowls)
    (holding ?a - movable)
    (hidden ?a - movable)
    (hand-empty))

  ; Cannot Pick while holding something, an object that is blocked or has something on it, or out of
  ; a closed drawer.
  (:action pick
    :parameters (?a - movable ?b - object)
    :precondition (and (hand-empty) (not (hidden ?a))
                       (or (on ?a ?b) (inside ?a ?b))
                       (not (closed ?b))
                       (forall (?c - movable)
                         (imply (not (= ?c ?a)) (and (not (blocking ?c ?a)) (not (on ?c ?a))))))
    :effect (and (holding ?a) (not (hand-empty))
                 (not (on ?a ?b)) (not (inside ?a ?b))
                 ; once picked, ?a no longer blocks what it blocked
                 (forall (?c - movable) (when (not (= ?a ?c)) (not (blocking ?a ?c))))))

  ; Can only Place what is held, and only onto a surface: a shelf, the table, a drawer or a
  ; container object (bowl); into the bin only by Toss. Nothing is stacked on another movable
  ; object: such plans are symbolically valid but no shelf scene holds them, and they waste the
  ; optimiser's time.
  (:action place
    :parameters (?a - movable ?b - object)
    :precondition (and (holding ?a) (not (= ?a ?b)) (not (closed ?b))
                       (or (container ?b) (forall (?m - movable) (not (= ?m ?b))))
                       (forall (?x - bin) (not (= ?x ?b))))
    :effect (and (hand-empty) (not (holding ?a))
                 (when (container ?b) (inside ?a ?b))
                 (when (not (container ?b)) (on ?a ?b))))

  (:action toss
    :parameters (?a - movable ?b - bin)
    :precondition (holding ?a)
    :effect (and (hand-empty) (not (holding ?a)) (inside ?a ?b)))

  ; Cannot Open or Close while holding something. An opened drawer is opened further only to
  ; reveal what is hidden in it; opening shows the drawer's contents.
  (:action open
    :parameters (?d - drawer)
    :precondition (and (hand-empty)
                       (or (closed ?d) (exists (?x - movable) (and (hidden ?x) (inside ?x ?d)))))
    :effect (and (opened ?d) (not (closed ?d))
                 (forall (?x - movable) (when (inside ?x ?d) (not (hidden ?x))))))

  (:action close
    :parameters (?d - drawer)
    :precondition (and (hand-empty) (opened ?d))
    :effect (and (closed ?d) (not (opened ?d))))
)
