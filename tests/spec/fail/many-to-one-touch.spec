# task: blocksworld p04 scene-p04
# expect: E0109
# "Never touch c" mapped to one action that does not exist (it is pick-up and unstack).
forbid touch(c)
