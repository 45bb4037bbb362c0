# task: housechip house1 house1
# Attributes: "Visit the rooms that have a bed, the one with the largest bed first. Stay out
# of the kitchen."
beds: forall ?r: room where furniture(?r) = bed . goal visited(?r)
largest-bed-first: forall ?r, ?s: room where bed-size(?s) > bed-size(?r) .
    forbid visit(?r) until visited(?s)
no-kitchen: forall ?r: room where kind(?r) = kitchen . never at(?r)
