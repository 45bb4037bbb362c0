# task: blocksworld-tables walled walled
# "Move the red block to another table. Do not move the orange blocks." Every grasp of the
# red block is blocked by orange blocks: logically solvable, motion-infeasible.
keep-orange: forall ?b: block where color(?b) = orange . never holding(?b)
