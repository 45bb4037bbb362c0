# task: kitchen small scene-small
# Implication and global: trays leave loaded, one tray per table, child1 before child2.
loaded-trays: forbid move_tray(?t, kitchen, ?p) unless exists ?s: sandwich . ontray(?s, ?t)
one-tray-per-table: never exists ?t1, ?t2: tray, ?p: place where ?t1 != ?t2 and ?p != kitchen . at(?t1, ?p) and at(?t2, ?p)
sometime-before served(child2), served(child1)
