# task: blocksworld p04 scene-p04
# expect: E0203
never exists ?b: block where colour(?b) = red . holding(?b)
