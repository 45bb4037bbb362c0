# task: blocksworld p04 scene-p04
# expect: E0101
always forall ?b: blocks . not holding(?b) or clear(?b)
