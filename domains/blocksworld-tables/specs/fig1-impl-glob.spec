# task: blocksworld-tables fig1 fig1
# Implication and global: "Move the red block to the other table. Nothing may ever be put on
# the blue block, and red is not touched before green is on the other table."
blue-clear: never exists ?x: block . on(?x, blue)
green-first: forbid pick-up(red, ?t) until on-table(green, table1)
