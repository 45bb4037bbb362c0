; expect: E0104
(define (domain rooms)
  (:requirements :strips :typing)
  (:types robot room)
  (:predicates (at ?r - robot ?where - room))
  (:action move
    :parameters (?r - robot ?from ?to - room)
    :precondition (at ?r ?frm)
    :effect (and (at ?r ?to) (not (at ?robot ?from)))))
