# task: blocksworld-tables fig1 fig1
# Global: "Move the red block to another table. Never pick up orange1 or orange2."
keep-orange: never holding(orange1) or holding(orange2)
