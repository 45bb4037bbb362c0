"""The motion peer for `castl bench motion`: OMPL's RRTConnect with pybullet's collision checks
on the Panda URDF that pybullet_data ships, on the queries castl passes (JSON on stdin), with
the same extension range and edge resolution as castl's planner. Prints one JSON object.

Needs `pip install ompl pybullet` (OMPL 2.0 has working Python bindings for CPython 3.11).
"""
import json
import math
import sys
import time

import pybullet as p
import pybullet_data
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

LOWER = [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973]
UPPER = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]


def world(boxes, base):
    p.resetSimulation()
    robot = p.loadURDF(
        "franka_panda/panda.urdf",
        basePosition=base[:3],
        baseOrientation=p.getQuaternionFromEuler([0, 0, base[3]]),
        useFixedBase=True,
        flags=p.URDF_USE_SELF_COLLISION,
    )
    bodies = []
    for (x, y, z, yaw, sx, sy, sz) in boxes:
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[sx / 2, sy / 2, sz / 2])
        bodies.append(
            p.createMultiBody(0, shape, basePosition=[x, y, z], baseOrientation=p.getQuaternionFromEuler([0, 0, yaw]))
        )
    floor = p.createCollisionShape(p.GEOM_BOX, halfExtents=[5, 5, 0.5])
    bodies.append(p.createMultiBody(0, floor, basePosition=[0, 0, -0.5]))
    # Joints 0..6 are the arm, 9 and 10 the fingers (open).
    arm = [i for i in range(p.getNumJoints(robot)) if p.getJointInfo(robot, i)[2] == p.JOINT_REVOLUTE][:7]
    fingers = [i for i in range(p.getNumJoints(robot)) if p.getJointInfo(robot, i)[2] == p.JOINT_PRISMATIC]
    for f in fingers:
        p.resetJointState(robot, f, 0.04)
    names = {p.getJointInfo(robot, i)[12].decode(): i for i in range(p.getNumJoints(robot))}
    # Pairs joined through fixed links collide at every configuration: the link7/hand pair
    # (through link8), and the hand with its fingers.
    skip = set()
    hand = names.get("panda_hand")
    link7 = names.get("panda_link7")
    for a, b in [(link7, hand)] + [(hand, f) for f in fingers] + [(fingers[0], fingers[1])]:
        if a is not None and b is not None:
            skip.add((min(a, b), max(a, b)))
    return robot, arm, bodies, skip


def main():
    job = json.load(sys.stdin)
    try:
        ou.setLogLevel(ou.LogLevel.LOG_WARN)
    except AttributeError:
        ou.setLogLevel(ou.LOG_WARN)
    p.connect(p.DIRECT)
    p.setAdditionalSearchPath(pybullet_data.getDataPath())
    out = []
    for q in job["queries"]:
        robot, arm, bodies, skip = world(q["boxes"], q["base"])
        checks = [0]
        check_time = [0.0]

        def valid(state):
            t0 = time.perf_counter()
            checks[0] += 1
            for i, j in enumerate(arm):
                p.resetJointState(robot, j, state[i])
            p.performCollisionDetection()
            ok = True
            for c in p.getContactPoints(bodyA=robot):
                if c[8] >= 0:
                    continue
                if c[2] == robot:
                    a, b = min(c[3], c[4]), max(c[3], c[4])
                    if abs(a - b) <= 1 or (a, b) in skip:
                        continue
                ok = False
                break
            check_time[0] += time.perf_counter() - t0
            return ok

        space = ob.RealVectorStateSpace(7)
        bounds = ob.RealVectorBounds(7)
        for i in range(7):
            bounds.setLow(i, LOWER[i])
            bounds.setHigh(i, UPPER[i])
        space.setBounds(bounds)
        ss = og.SimpleSetup(space)
        ss.setStateValidityChecker(valid)
        si = ss.getSpaceInformation()
        si.setStateValidityCheckingResolution(job["resolution"] / space.getMaximumExtent())
        planner = og.RRTConnect(si)
        planner.setRange(job["range"])
        ss.setPlanner(planner)
        def config(values):
            s = space.allocState()
            for i in range(7):
                s[i] = values[i]
            return s

        ends_valid = valid(config(q["start"])) and valid(config(q["goal"]))
        times = []
        solved = 0
        for run in range(job["runs"]):
            ss.clear()
            ss.setStartAndGoalStates(config(q["start"]), config(q["goal"]))
            t0 = time.perf_counter()
            r = ss.solve(job["timeout"])
            ok = ss.haveExactSolutionPath()
            if ok:
                ss.simplifySolution(job["timeout"])
            times.append(time.perf_counter() - t0)
            solved += 1 if ok else 0
        out.append({
            "times": times,
            "solved": solved,
            "checks": checks[0],
            "check_time": check_time[0],
            "ends_valid": ends_valid,
        })
    json.dump({"results": out}, sys.stdout)


if __name__ == "__main__":
    main()
