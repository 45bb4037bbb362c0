; expect: E0101
(define (domain rooms)
  (:requirements :strips :typing)
  (:types robot room)
  (:predicates (at ?r - robot ?where - rom)))
