# task: blocksworld p04 scene-p04
# Implication: nothing goes onto b until b stands on d (latched);
# c is only stacked onto while it is on the table (state-conditioned).
b-first: forbid stack(?x, b) until on(b, d)
c-grounded: forbid stack(?x, c) unless ontable(c)
