# task: blocksworld p04 scene-p04
# Attributes: never a bigger block on a smaller one (c, the base, aside); fragile blocks
# never stand on the table; a blue block is picked up only once some red block has been
# held (latched); c is held at most once.
small-on-big: never exists ?x, ?y: block where size(?x) > size(?y) and ?x != c . on(?x, ?y)
forall ?f: block where fragile(?f) . never ontable(?f)
blue-after-red: forbid pick-up(?b) where color(?b) = blue
    until exists ?r: block where color(?r) = red . holding(?r)
at-most-once holding(c)
