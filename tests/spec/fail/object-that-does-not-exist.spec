# task: blocksworld p04 scene-p04
# expect: E0103
never holding(block5)
forbid unstack(c, blockd)
