# task: blocksworld-tables fig1 fig1
# No: eventual only. "Move the red block to the other table and put the blue block on top of it."
blue-on-red: goal on(blue, red)
