# task: housechip house1 house1
# Implication: "Visit room1 before room3."
room1-first: forbid visit(room3) until visited(room1)
