; expect: E0107
(define (domain mini)
  (:requirements :strips)
  (:predicates (p ?x) (q ?x))
  (:action flip :parameters (?x) :precondition (p ?x) :effect (q ?x))
  (:action flip :parameters (?x) :precondition (q ?x) :effect (p ?x)))
