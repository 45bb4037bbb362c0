; expect: E0010
(define (domain fuel)
  (:requirements :strips :numeric-fluents)
  (:predicates (at-goal))
  (:functions (fuel) - number)
  (:action drive
    :parameters ()
    :precondition (> (fuel) 0)
    :effect (and (at-goal) (decrease (fuel) 1))))
