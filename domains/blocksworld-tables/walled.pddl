; Logically solvable, motion-infeasible under the constraint: the red block stands between
; four orange ones, too close for the fingers on every side, and the spec says the orange
; blocks must not move. Without the spec, castl moves an orange block first.
(define (problem walled)
  (:domain blocksworld-tables)
  (:objects red orange1 orange2 orange3 orange4 - block
            table0 table1 - table)
  (:init (hand-empty)
         (on-table red table0) (on-table orange1 table0) (on-table orange2 table0)
         (on-table orange3 table0) (on-table orange4 table0)
         (clear red) (clear orange1) (clear orange2) (clear orange3) (clear orange4))
  (:goal (and (on-table red table1))))
