# task: housechip house1 house1
# Global: "Never go into the kitchen (room2)."
no-kitchen: never at(room2)
