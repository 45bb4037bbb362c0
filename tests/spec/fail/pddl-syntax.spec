# task: blocksworld p04 scene-p04
# expect: E0201
(always (not (holding c)))
