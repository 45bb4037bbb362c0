; house1 with a wardrobe across room1 from wall to wall (split.json): d01 opens onto its west
; part, but room1's centre lies in its east part, which d13 and d14 open onto. Visiting room1
; after coming in through d01 fails in motion; the loop learns that only that way in fails
; (a sound lemma) and goes round through the kitchen and room3.
(define (problem split)
  (:domain housechip)
  (:objects room0 room1 room2 room3 room4 - room
            d01 d02 d23 d13 d14 - door
            k01 k02 k23 k13 k14 - key)
  (:init (at room0)
         (connects d01 room0 room1) (connects d01 room1 room0)
         (connects d02 room0 room2) (connects d02 room2 room0)
         (connects d23 room2 room3) (connects d23 room3 room2)
         (connects d13 room1 room3) (connects d13 room3 room1)
         (connects d14 room1 room4) (connects d14 room4 room1)
         (locked d01) (locked d02) (locked d23) (locked d13) (locked d14)
         (key-at k01 room0) (key-at k02 room0) (key-at k23 room2) (key-at k13 room3) (key-at k14 room1)
         (opens k01 d01) (opens k02 d02) (opens k23 d23) (opens k13 d13) (opens k14 d14))
  (:goal (and (visited room1))))
