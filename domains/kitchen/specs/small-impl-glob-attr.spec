# task: kitchen small scene-small
# Attributes: the children under 6 are served before anyone older than 8; the blue tray
# never goes to table2; everyone is served within 30 steps.
young-first: forbid serve_sandwich(?s, ?c, ?t, ?p) where age(?c) > 8
    until forall ?y: child where age(?y) < 6 . served(?y)
forall ?t: tray where color(?t) = blue . never at(?t, table2)
within 30 forall ?c: child . served(?c)
