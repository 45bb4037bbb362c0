(define (domain four) (:requirements :strips)
 (:predicates (r ?a ?b ?c ?d) (mark ?a) (done))
 (:action link :parameters (?a ?b ?c ?d) :precondition (and (mark ?a) (mark ?b) (mark ?c) (mark ?d)) :effect (r ?a ?b ?c ?d))
 (:action finish :parameters (?a ?b ?c ?d) :precondition (r ?a ?b ?c ?d) :effect (done)))