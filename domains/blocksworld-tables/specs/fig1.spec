# task: blocksworld-tables fig1 fig1
# "Move the red block to another table. Do not move the orange blocks." (the goal says the
# first sentence; this spec the second).
keep-orange: forall ?b: block where color(?b) = orange . never holding(?b)
