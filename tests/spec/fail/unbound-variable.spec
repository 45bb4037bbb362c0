# task: blocksworld p04 scene-p04
# expect: E0104
never holding(?b)
forbid pick-up(?x) unless clear(?y)
