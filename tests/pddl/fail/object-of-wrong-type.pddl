; expect: E0106
(define (domain rooms)
  (:requirements :strips :typing)
  (:types robot room)
  (:predicates (at ?r - robot ?where - room) (connected ?a ?b - room))
  (:action move
    :parameters (?r - robot ?from ?to - room)
    :precondition (and (at ?r ?from) (connected ?from ?to))
    :effect (and (at ?r ?to) (not (at ?r ?from)))))
(define (problem rooms-1)
  (:domain rooms)
  (:objects r1 - robot kitchen hall - room)
  (:init (at r1 kitchen) (connected kitchen r1))
  (:goal (at hall kitchen)))
