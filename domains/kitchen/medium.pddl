; A middle-sized child-snack task in the IPC-2014 format (the evaluation's Kitchen class 2):
; four children at three tables, two allergic to gluten.
(define (problem snack-medium)
  (:domain child-snack)
  (:objects
    child1 child2 child3 child4 - child
    bread1 bread2 bread3 bread4 - bread-portion
    content1 content2 content3 content4 - content-portion
    tray1 tray2 - tray
    table1 table2 table3 - place
    sandw1 sandw2 sandw3 sandw4 - sandwich)
  (:init
    (at tray1 kitchen) (at tray2 kitchen)
    (at_kitchen_bread bread1) (at_kitchen_bread bread2) (at_kitchen_bread bread3) (at_kitchen_bread bread4)
    (at_kitchen_content content1) (at_kitchen_content content2) (at_kitchen_content content3) (at_kitchen_content content4)
    (no_gluten_bread bread2) (no_gluten_bread bread4) (no_gluten_content content1) (no_gluten_content content3)
    (allergic_gluten child1) (allergic_gluten child4) (not_allergic_gluten child2) (not_allergic_gluten child3)
    (waiting child1 table1) (waiting child2 table2) (waiting child3 table3) (waiting child4 table1)
    (notexist sandw1) (notexist sandw2) (notexist sandw3) (notexist sandw4))
  (:goal (and (served child1) (served child2) (served child3) (served child4))))
