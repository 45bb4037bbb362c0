# task: kitchen small scene-small
# Implication: a tray leaves the kitchen only while it carries a sandwich.
loaded-trays: forbid move_tray(?t, kitchen, ?p) unless exists ?s: sandwich . ontray(?s, ?t)
