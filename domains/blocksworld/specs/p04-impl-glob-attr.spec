# task: blocksworld p04 scene-p04
# Attributes: never put a bigger block on a smaller one once it leaves the table;
# fragile blocks are never put down on the table; blue blocks are picked up only
# after every red block is off the table.
small-on-big: never exists ?x, ?y: block where size(?x) > size(?y) and ?x != c . on(?x, ?y)
forall ?f: block where fragile(?f) . never holding(?f) and ontable(?f)
blue-after-red: forbid pick-up(?b) where color(?b) = blue
    unless forall ?r: block where color(?r) = red . not ontable(?r)
at-most-once holding(a)
