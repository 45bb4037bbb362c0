# task: housechip house1 house1
# No: eventual constraints only. "Visit the two bedrooms, and the bathroom too."
also-bath: goal visited(room4)
