; The CaStL paper's Fig. 1: "Move the red block to another table. Do not move the orange
; blocks." The red block's neighbours stand so close that every direct grasp is blocked; the
; green one may be moved.
(define (problem fig1)
  (:domain blocksworld-tables)
  (:objects red orange1 orange2 green blue - block
            table0 table1 - table)
  (:init (hand-empty)
         (on-table red table0) (on-table orange1 table0) (on-table orange2 table0)
         (on-table green table0) (on-table blue table1)
         (clear red) (clear orange1) (clear orange2) (clear green) (clear blue))
  (:goal (and (on-table red table1))))
