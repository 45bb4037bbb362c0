; Upper case, comments everywhere, both forms in one file.
(DEFINE (DOMAIN Mini) ; the domain
  (:REQUIREMENTS :STRIPS :TYPING :NEGATIVE-PRECONDITIONS)
  (:TYPES Thing)
  (:PREDICATES (P ?X - Thing) ; comment
               (Q ?X - Thing))
  (:ACTION Flip
    :PARAMETERS (?X - Thing)
    :PRECONDITION (AND (P ?X) (NOT (Q ?X)))
    :EFFECT (AND (Q ?X) (NOT (P ?X)))))
(define (problem mini-1) (:domain MINI)
  (:objects A B - thing)
  (:init (p a) (P B))
  (:goal (and (q a) (Q b))))
