# task: blocksworld p04 scene-p04
# Global: a never lands on b; whenever e is held, b is clear.
never on(a, b)
e-needs-room: always holding(e) implies clear(b)
