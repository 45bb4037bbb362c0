# task: kitchen p01 scene-p01
# expect: E0106
never served(tray1)
forbid move_tray(child1, kitchen, ?p)
