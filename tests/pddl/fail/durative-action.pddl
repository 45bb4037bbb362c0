; expect: E0010
(define (domain timed)
  (:requirements :strips :durative-actions)
  (:predicates (p) (q))
  (:durative-action go
    :parameters ()
    :duration (= ?duration 5)
    :condition (at start (p))
    :effect (at end (q))))
