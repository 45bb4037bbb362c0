# task: housechip house1 house1
# Implication and global: "Visit room3 before room1, and never pick up key k02."
room3-first: forbid visit(room1) until visited(room3)
keep-k02: never holding(k02)
