# task: blocksworld p04 scene-p04
# expect: E0105
# The LLM dropped stack's second parameter.
forbid stack(?x) until on(b, d)
