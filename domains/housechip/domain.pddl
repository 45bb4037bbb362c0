; HouseChip, the CaStL paper's custom domain (inspired by AutoTAMP's HouseWorld and Chip's
; Challenge): a robot starts in one room and must visit rooms; doors are locked, and each is
; opened by its key. Written for castl; `castl tamp` grounds each step in a path on the map.
(define (domain housechip)
  (:requirements :strips :typing :negative-preconditions :existential-preconditions)
  (:types room door key)
  (:predicates
    (at ?r - room)
    (visited ?r - room)
    (holding ?k - key)
    (locked ?d - door)
    (connects ?d - door ?from - room ?to - room)
    (key-at ?k - key ?r - room)
    (opens ?k - key ?d - door))

  (:action move
    :parameters (?from - room ?to - room ?d - door)
    :precondition (and (at ?from) (connects ?d ?from ?to) (not (locked ?d)))
    :effect (and (not (at ?from)) (at ?to)))

  (:action pick-up
    :parameters (?k - key ?r - room)
    :precondition (and (at ?r) (key-at ?k ?r))
    :effect (and (holding ?k) (not (key-at ?k ?r))))

  (:action unlock
    :parameters (?d - door ?k - key ?r - room)
    :precondition (and (at ?r) (holding ?k) (opens ?k ?d) (locked ?d)
                       (exists (?o - room) (connects ?d ?r ?o)))
    :effect (not (locked ?d)))

  (:action visit
    :parameters (?r - room)
    :precondition (at ?r)
    :effect (visited ?r)))
