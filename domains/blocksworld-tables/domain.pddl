; BlocksWorld on several tables, as in the CaStL paper (Guo, Kingston, Kavraki, ICRA 2025):
; a Panda arm moves blocks between tables. Written for castl; the paper's JSON examples use
; these names: ["pick-up", "block0", "table0"], ["not", "on_table", "block0", "table1"].
(define (domain blocksworld-tables)
  (:requirements :strips :typing)
  (:types block table)
  (:predicates
    (on ?x - block ?y - block)
    (on-table ?x - block ?t - table)
    (clear ?x - block)
    (holding ?x - block)
    (hand-empty))

  (:action pick-up
    :parameters (?x - block ?t - table)
    :precondition (and (clear ?x) (on-table ?x ?t) (hand-empty))
    :effect (and (not (on-table ?x ?t)) (not (clear ?x)) (not (hand-empty)) (holding ?x)))

  (:action put-down
    :parameters (?x - block ?t - table)
    :precondition (holding ?x)
    :effect (and (not (holding ?x)) (clear ?x) (hand-empty) (on-table ?x ?t)))

  (:action stack
    :parameters (?x - block ?y - block)
    :precondition (and (holding ?x) (clear ?y))
    :effect (and (not (holding ?x)) (not (clear ?y)) (clear ?x) (hand-empty) (on ?x ?y)))

  (:action unstack
    :parameters (?x - block ?y - block)
    :precondition (and (on ?x ?y) (clear ?x) (hand-empty))
    :effect (and (holding ?x) (clear ?y) (not (clear ?x)) (not (hand-empty)) (not (on ?x ?y)))))
