# task: blocksworld p04 scene-p04
# expect: E0205
# "Never hold the orange block" written without its negation: false in the initial state.
keep-orange: always holding(c)
