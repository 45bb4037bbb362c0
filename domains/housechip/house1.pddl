; Five rooms, five locked doors, a key for each. Visit the two bedrooms.
(define (problem house1)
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
         (key-at k01 room0) (key-at k02 room0) (key-at k23 room2) (key-at k13 room1) (key-at k14 room1)
         (opens k01 d01) (opens k02 d02) (opens k23 d23) (opens k13 d13) (opens k14 d14))
  (:goal (and (visited room1) (visited room3))))
