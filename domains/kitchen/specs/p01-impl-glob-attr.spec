# task: kitchen p01 scene-p01
# Attributes: the youngest (under 6) are served before anyone older than 8 (who are
# not allergic, so only `serve_sandwich` serves them);
# the blue tray never goes to table3.
young-first: forbid serve_sandwich(?s, ?c, ?t, ?p) where age(?c) > 8
    until forall ?y: child where age(?y) < 6 . served(?y)
forall ?t: tray where color(?t) = blue . never at(?t, table3)
one-tray-per-table: never exists ?t1, ?t2: tray, ?p: place where ?t1 != ?t2 and ?p != kitchen . at(?t1, ?p) and at(?t2, ?p)
within 40 forall ?c: child . served(?c)
