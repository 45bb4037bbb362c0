# task: kitchen p01 scene-p01
# expect: E0109 E0105 E0103 E0204 E0104
forbid serve(?s, ?c)
forbid move_tray(?t, kitchen)
never served(child9)
forall ?c: child where likes(?c, pickles) . sometime served(?c)
always waiting(?kid, table1) implies served(child1)
