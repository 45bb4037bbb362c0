# task: kitchen small scene-small
# No: eventual only. "Serve the children and bring both trays back to the kitchen."
trays-home: goal forall ?t: tray . at(?t, kitchen)
