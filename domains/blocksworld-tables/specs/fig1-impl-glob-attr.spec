# task: blocksworld-tables fig1 fig1
# Attributes: "Move the red block to another table. Do not move the orange blocks, and do not
# pick up the red block before every green block is off the first table."
keep-orange: forall ?b: block where color(?b) = orange . never holding(?b)
green-first: forbid pick-up(red, ?t)
    until forall ?g: block where color(?g) = green . not on-table(?g, table0)
