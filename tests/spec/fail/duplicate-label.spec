# task: blocksworld p04 scene-p04
# expect: E0107
safe: never on(a, b)
safe: never on(b, a)
