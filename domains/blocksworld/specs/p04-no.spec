# task: blocksworld p04 scene-p04
# No extra constraints: only an eventual one, on top of the problem's goal.
tower-base: goal on(d, c) and clear(a)
