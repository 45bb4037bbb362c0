# task: blocksworld p04 scene-p04
# expect: E0208
forbid pick-up(?b) where clear(?b) unless handempty
