# task: kitchen p01 scene-p01
# Implication: a tray leaves the kitchen only while it carries a sandwich.
loaded-trays: forbid move_tray(?t, kitchen, ?p) unless exists ?s: sandwich . ontray(?s, ?t)
