; expect: E0006
(define (domain mini)
  (:requirements :strips :negative-precondition)
  (:predicates (p)))
