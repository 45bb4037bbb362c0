#!/usr/bin/env python3
"""Writes the authored LLM transcripts under tests/llm/<case>/ (NNN-response.json in the
order castl's stages ask, plus case.json for the test). The answers are written by hand
below, not captured from a live model: they stand in for one, so that `castl run --replay`
exercises the real client, the stages, the correction loop and the semantic check over real
HTTP. Run it from the repository root after changing a case: python3 tests/llm/author.py"""
import json, os

BT = "domains/blocksworld-tables"
BW = "domains/blocksworld"
KT = "domains/kitchen"
HC = "domains/housechip"

def ok():
    return {"match": True, "part": "constraints", "why": ""}

# Per case: the files, the task in words, then the stage answers in order. A stage answer is
# (stage, text); "resolve" is text, "classify" and "semantic" JSON, "goal" PDDL, "translate"
# castl DSL. Two answers for one stage mean a correction round.
CASES = {
    "bt-no": dict(
        files=(BT, "fig1.pddl", "fig1.json", "specs/fig1-no.spec"),
        task="Move the red block to the other table and put the blue block on top of it.",
        answers=[
            ("resolve", "The block red must end on table1. The block blue must end on red."),
            ("classify", {"implication": False, "global": False}),
            ("goal", "(:goal (and (on-table red table1) (on blue red)))"),
            ("semantic", ok()),
        ]),
    "bt-impl": dict(
        files=(BT, "fig1.pddl", "fig1.json", "specs/fig1-impl.spec"),
        task="Move the red block to the other table, but don't pick it up before the green block is over there.",
        answers=[
            ("resolve", "The block red must end on table1. The robot may not pick up red until green is on table1."),
            ("classify", {"implication": True, "global": False}),
            ("goal", "(:goal (and (on-table red table1)))"),
            ("translate", "green-first: forbid pick-up(red, ?t) until on-table(green, table1)"),
            ("semantic", ok()),
        ]),
    "bt-glob": dict(
        files=(BT, "fig1.pddl", "fig1.json", "specs/fig1-glob.spec"),
        task="Move the red block to another table. Never pick up orange1 or orange2.",
        answers=[
            ("resolve", "The block red must end on table1. The robot must never hold orange1 or orange2."),
            ("classify", {"implication": False, "global": True}),
            ("goal", "(:goal (and (on-table red table1)))"),
            # An object mixed up: castl cannot know, the semantic check reads it back and
            # sends the translation round again.
            ("translate", "keep-orange: never holding(orange1) or holding(green)"),
            ("semantic", {"match": False, "part": "constraints", "why": "The request forbids picking up orange1 and orange2; the compiled constraint forbids orange1 and green, and says nothing of orange2."}),
            ("translate", "keep-orange: never holding(orange1) or holding(orange2)"),
            ("semantic", ok()),
        ]),
    "bt-impl-glob": dict(
        files=(BT, "fig1.pddl", "fig1.json", "specs/fig1-impl-glob.spec"),
        task="Get the red block onto the other table. Nothing may ever be put on the blue block, and leave red alone until green is on the other table.",
        answers=[
            ("resolve", "The block red must end on table1. No block may ever be on blue. The robot may not pick up red until green is on table1."),
            ("classify", {"implication": True, "global": True}),
            ("goal", "(:goal (and (on-table red table1)))"),
            ("translate", "blue-clear: never exists ?x: block . on(?x, blue)\ngreen-first: forbid pick-up(red, ?t) until on-table(green, table1)"),
            ("semantic", ok()),
        ]),
    "bt-impl-glob-attr": dict(
        files=(BT, "fig1.pddl", "fig1.json", "specs/fig1-impl-glob-attr.spec"),
        task="Move the red block to another table. Do not move the orange blocks, and don't touch the red one before every green block is off the first table.",
        answers=[
            ("resolve", "The block red must end on table1. The robot must never hold orange1 or orange2. The robot may not pick up red until green is not on table0."),
            ("classify", {"implication": True, "global": True}),
            ("goal", "(:goal (and (on-table red table1)))"),
            ("translate", "keep-orange: forall ?b: block where color(?b) = orange . never holding(?b)\ngreen-first: forbid pick-up(red, ?t) until not on-table(green, table0)"),
            ("semantic", ok()),
        ]),
    "bw-no": dict(
        files=(BW, "p04.pddl", "scene-p04.json", "specs/p04-no.spec"),
        task="Build the tower a on e on b on d on c, and make sure nothing ends up on a.",
        answers=[
            ("resolve", "At the end a must be on e, e on b, b on d and d on c, and a must be clear."),
            ("classify", {"implication": False, "global": False}),
            ("goal", "(:goal (and (on a e) (on e b) (on b d) (on d c) (clear a)))"),
            ("semantic", ok()),
        ]),
    "bw-impl": dict(
        files=(BW, "p04.pddl", "scene-p04.json", "specs/p04-impl.spec"),
        task="Build the tower a-e-b-d-c. Don't stack anything on b until b sits on d, and only stack onto c while c is on the table.",
        answers=[
            ("resolve", "At the end a is on e, e on b, b on d and d on c. The robot may not stack a block on b until b is on d. The robot may stack a block on c only while c is on the table."),
            ("classify", {"implication": True, "global": False}),
            ("goal", "(:goal (and (on a e) (on e b) (on b d) (on d c)))"),
            ("translate", "b-first: forbid stack(?x, b) until on(b, d)\nc-grounded: forbid stack(?x, c) unless ontable(c)"),
            ("semantic", ok()),
        ]),
    "bw-glob": dict(
        files=(BW, "p04.pddl", "scene-p04.json", "specs/p04-glob.spec"),
        task="Build the tower a-e-b-d-c. The red block must never be put on b, and whenever you hold e, b has to be clear.",
        answers=[
            ("resolve", "At the end a is on e, e on b, b on d and d on c. Block a must never be on b. Whenever the robot holds e, b must be clear."),
            ("classify", {"implication": False, "global": True}),
            ("goal", "(:goal (and (on a e) (on e b) (on b d) (on d c)))"),
            # A wrong arity and an unknown object first: castl's diagnostics correct them.
            ("translate", "never on(a, b, c)\ne-needs-room: always holding(e) implies clear(f)"),
            ("translate", "never on(a, b)\ne-needs-room: always holding(e) implies clear(b)"),
            ("semantic", ok()),
        ]),
    "bw-impl-glob": dict(
        files=(BW, "p04.pddl", "scene-p04.json", "specs/p04-impl-glob.spec"),
        task="Build the tower a-e-b-d-c without ever putting a on b, stack nothing on b before it stands on d, and b must be on d at some point before a goes on e.",
        answers=[
            ("resolve", "At the end a is on e, e on b, b on d and d on c. Block a must never be on b. The robot may not stack a block on b until b is on d. Before a is on e, b must have been on d."),
            ("classify", {"implication": True, "global": True}),
            ("goal", "(:goal (and (on a e) (on e b) (on b d) (on d c)))"),
            ("translate", "never on(a, b)\nb-first: forbid stack(?x, b) until on(b, d)\nsometime-before on(a, e), on(b, d)"),
            ("semantic", ok()),
        ]),
    "bw-impl-glob-attr": dict(
        files=(BW, "p04.pddl", "scene-p04.json", "specs/p04-impl-glob-attr.spec"),
        task="Build the tower a-e-b-d-c. Never put a bigger block on a smaller one (the orange base aside), fragile blocks never go on the table, pick up blue blocks only after you've held a red one, and hold c at most once.",
        answers=[
            ("resolve", "At the end a is on e, e on b, b on d and d on c. No block may be on a smaller block, except c. The fragile block e may never be on the table. The robot may not pick up b or d until it has held a. The robot may hold c at most once."),
            ("classify", {"implication": True, "global": True}),
            ("goal", "(:goal (and (on a e) (on e b) (on b d) (on d c)))"),
            ("translate", "small-on-big: never exists ?x, ?y: block where size(?x) > size(?y) and ?x != c . on(?x, ?y)\nforall ?f: block where fragile(?f) . never ontable(?f)\nblue-after-red: forbid pick-up(?b) where color(?b) = blue until exists ?r: block where color(?r) = red . holding(?r)\nat-most-once holding(c)"),
            ("semantic", ok()),
        ]),
    "kt-no": dict(
        files=(KT, "small.pddl", "scene-small.json", "specs/small-no.spec"),
        task="Serve every child, and bring both trays back to the kitchen when you're done.",
        answers=[
            ("resolve", "At the end child1, child2 and child3 must be served, and tray1 and tray2 must be at the kitchen."),
            ("classify", {"implication": False, "global": False}),
            ("goal", "(:goal (and (served child1) (served child2) (served child3) (at tray1 kitchen) (at tray2 kitchen)))"),
            ("semantic", ok()),
        ]),
    "kt-impl": dict(
        files=(KT, "small.pddl", "scene-small.json", "specs/small-impl.spec"),
        task="Serve all the children. A tray may only leave the kitchen with a sandwich on it.",
        answers=[
            ("resolve", "At the end child1, child2 and child3 must be served. The robot may move a tray from the kitchen to a place only while some sandwich is on that tray."),
            ("classify", {"implication": True, "global": False}),
            ("goal", "(:goal (and (served child1) (served child2) (served child3)))"),
            # Missing action parameters (the paper's most common failure), then corrected.
            ("translate", "loaded-trays: forbid move_tray(?t, kitchen) unless exists ?s: sandwich . ontray(?s, ?t)"),
            ("translate", "loaded-trays: forbid move_tray(?t, kitchen, ?p) unless exists ?s: sandwich . ontray(?s, ?t)"),
            ("semantic", ok()),
        ]),
    "kt-glob": dict(
        files=(KT, "small.pddl", "scene-small.json", "specs/small-glob.spec"),
        task="Serve all the children, but never have two trays at the same table.",
        answers=[
            ("resolve", "At the end child1, child2 and child3 must be served. Two different trays must never be at the same table (the kitchen aside)."),
            ("classify", {"implication": False, "global": True}),
            ("goal", "(:goal (and (served child1) (served child2) (served child3)))"),
            ("translate", "one-tray-per-table: never exists ?t1, ?t2: tray, ?p: place where ?t1 != ?t2 and ?p != kitchen . at(?t1, ?p) and at(?t2, ?p)"),
            ("semantic", ok()),
        ]),
    "kt-impl-glob": dict(
        files=(KT, "small.pddl", "scene-small.json", "specs/small-impl-glob.spec"),
        task="Serve everyone. Trays leave the kitchen only loaded, no table ever gets two trays, and child1 is served before child2.",
        answers=[
            ("resolve", "At the end child1, child2 and child3 must be served. The robot may move a tray from the kitchen only while a sandwich is on it. Two trays must never be at the same table. Child1 must be served before child2 is."),
            ("classify", {"implication": True, "global": True}),
            ("goal", "(:goal (and (served child1) (served child2) (served child3)))"),
            ("translate", "loaded-trays: forbid move_tray(?t, kitchen, ?p) unless exists ?s: sandwich . ontray(?s, ?t)\none-tray-per-table: never exists ?t1, ?t2: tray, ?p: place where ?t1 != ?t2 and ?p != kitchen . at(?t1, ?p) and at(?t2, ?p)\nsometime-before served(child2), served(child1)"),
            ("semantic", ok()),
        ]),
    "kt-impl-glob-attr": dict(
        files=(KT, "small.pddl", "scene-small.json", "specs/small-impl-glob-attr.spec"),
        task="Serve all the kids, the little ones (under six) before anyone older than eight. Keep the blue tray away from table2, and be done within 30 steps.",
        answers=[
            ("resolve", "At the end child1, child2 and child3 must be served. The robot may not serve child2 until child1 and child3 are served. tray2 must never be at table2. Every child must be served within 30 steps."),
            ("classify", {"implication": True, "global": True}),
            ("goal", "(:goal (and (served child1) (served child2) (served child3)))"),
            ("translate", "young-first: forbid serve_sandwich(?s, child2, ?t, ?p) until served(child1) and served(child3)\nblue-away: never at(tray2, table2)\nwithin 30 served(child1) and served(child2) and served(child3)"),
            ("semantic", ok()),
        ]),
    "hc-no": dict(
        files=(HC, "house1.pddl", "house1.json", "specs/house1-no.spec"),
        task="Visit the two bedrooms, and the bathroom too.",
        answers=[
            ("resolve", "The robot must visit room1, room3 and room4."),
            ("classify", {"implication": False, "global": False}),
            # An unknown object first (there is no room5): corrected from castl's hint.
            ("goal", "(:goal (and (visited room1) (visited room3) (visited room5)))"),
            ("goal", "(:goal (and (visited room1) (visited room3) (visited room4)))"),
            ("semantic", ok()),
        ]),
    "hc-impl": dict(
        files=(HC, "house1.pddl", "house1.json", "specs/house1-impl.spec"),
        task="Go to both bedrooms, room1 first.",
        answers=[
            ("resolve", "The robot must visit room1 and room3. The robot may not visit room3 until it has visited room1."),
            ("classify", {"implication": True, "global": False}),
            ("goal", "(:goal (and (visited room1) (visited room3)))"),
            ("translate", "room1-first: forbid visit(room3) until visited(room1)"),
            ("semantic", ok()),
        ]),
    "hc-glob": dict(
        files=(HC, "house1.pddl", "house1.json", "specs/house1-glob.spec"),
        task="Visit both bedrooms. Never go into the kitchen.",
        answers=[
            ("resolve", "The robot must visit room1 and room3. The robot must never be in room2."),
            ("classify", {"implication": False, "global": True}),
            ("goal", "(:goal (and (visited room1) (visited room3)))"),
            ("translate", "no-kitchen: never at(room2)"),
            ("semantic", ok()),
        ]),
    "hc-impl-glob": dict(
        files=(HC, "house1.pddl", "house1.json", "specs/house1-impl-glob.spec"),
        task="Visit both bedrooms, the big one (room3) before room1, and never pick up the key k02.",
        answers=[
            ("resolve", "The robot must visit room1 and room3. The robot may not visit room1 until it has visited room3. The robot must never hold k02."),
            ("classify", {"implication": True, "global": True}),
            ("goal", "(:goal (and (visited room1) (visited room3)))"),
            ("translate", "room3-first: forbid visit(room1) until visited(room3)\nkeep-k02: never holding(k02)"),
            ("semantic", ok()),
        ]),
    "hc-impl-glob-attr": dict(
        files=(HC, "house1.pddl", "house1.json", "specs/house1-impl-glob-attr.spec"),
        task="You must visit the rooms that have a bed. But you should visit the one with the largest bed first. Stay out of the kitchen.",
        answers=[
            ("resolve", "The robot must visit room1 and room3. The robot should visit room3 first. The robot must never be in room2."),
            ("classify", {"implication": True, "global": True}),
            ("goal", "(:goal (and (visited room1) (visited room3)))"),
            ("translate", "largest-bed-first: forbid visit(room1) until visited(room3)\nno-kitchen: forall ?r: room where kind(?r) = kitchen . never at(?r)"),
            ("semantic", ok()),
        ]),
}

TOKENS = {"resolve": (900, 40), "classify": (140, 12), "goal": (760, 30), "translate": (1150, 70), "semantic": (260, 24)}
FENCE = {"resolve": "text", "classify": "json", "goal": "pddl", "translate": "castl", "semantic": "json"}

def main():
    root = os.path.dirname(os.path.abspath(__file__))
    for name, c in CASES.items():
        d = os.path.join(root, name)
        os.makedirs(d, exist_ok=True)
        for f in os.listdir(d):
            if f.endswith("-response.json"):
                os.remove(os.path.join(d, f))
        for i, (stage, a) in enumerate(c["answers"], 1):
            body = json.dumps(a) if isinstance(a, dict) else a
            p, q = TOKENS[stage]
            r = {"id": f"castl-authored-{i}", "object": "chat.completion",
                 "choices": [{"index": 0, "message": {"role": "assistant",
                              "content": f"```{FENCE[stage]}\n{body}\n```"}, "finish_reason": "stop"}],
                 "usage": {"prompt_tokens": p, "completion_tokens": q, "total_tokens": p + q}}
            with open(os.path.join(d, f"{i:03}-response.json"), "w") as fh:
                fh.write(json.dumps(r, indent=2) + "\n")
        dom, prob, scene, truth = c["files"]
        case = {"task": c["task"], "domain": f"{dom}/domain.pddl", "problem": f"{dom}/{prob}",
                "scene": f"{dom}/{scene}", "truth": f"{dom}/{truth}",
                "calls": len(c["answers"]),
                "corrections": len(c["answers"]) - len({s for s, _ in c["answers"]})}
        with open(os.path.join(d, "case.json"), "w") as fh:
            fh.write(json.dumps(case, indent=2) + "\n")

main()
