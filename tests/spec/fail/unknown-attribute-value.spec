# task: blocksworld p04 scene-p04
# expect: E0204
never exists ?b: block where color(?b) = purple . holding(?b)
