# task: kitchen p01 scene-p01
goal forall ?t: tray . at(?t, kitchen)
