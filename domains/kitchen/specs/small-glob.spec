# task: kitchen small scene-small
# Global: never two trays at one table.
one-tray-per-table: never exists ?t1, ?t2: tray, ?p: place where ?t1 != ?t2 and ?p != kitchen . at(?t1, ?p) and at(?t2, ?p)
