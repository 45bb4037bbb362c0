# task: blocksworld-tables fig1 fig1
# Implication: "Move the red block to the other table, but do not pick it up before the green
# block is on the other table."
green-first: forbid pick-up(red, ?t) until on-table(green, table1)
