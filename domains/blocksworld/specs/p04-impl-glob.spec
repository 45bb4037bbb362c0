# task: blocksworld p04 scene-p04
never on(a, b)
b-first: forbid stack(?x, b) until on(b, d)
sometime-before on(a, e), on(b, d)
