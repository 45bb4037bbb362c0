# task: blocksworld p04 scene-p04
# expect: E0102
never on-table(c) and holding(a)
