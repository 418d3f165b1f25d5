#!/usr/bin/env python3
"""Compare torpl's smoothed paths with OMPL's RRT* on the same problems.

For every move of the mill-lathe example and of the wall scene of the
planning tests (at 1, 2 and 3 degree steps), this script

1. runs `torpl plan CELL --from P --to Q [--holding] --format json`, and takes
   the start and goal configurations of its trajectory (its first and last
   waypoint), its A* path's effector length and its smoothed path's;
2. rebuilds the arm and the scene from the cell file, independently of
   torpl: the skeleton of TORPL.md section 1a, each link a capsule, the held
   part a box at the effector (upright, its x axis along the arm plane), every
   body a box placed by `at` and `rpy_deg`, all tested with FCL (python-fcl);
   the start and target devices' bodies left out for the part and the last
   link's end within the approach radius of their positions, as in torpl;
3. checks torpl's smoothed path, the natural cubic spline through its
   waypoints parametrised by chord length, at the true size (no margin) at
   points no joint moves more than 0.1 degree apart;
4. solves the same problem with OMPL's RRT* (joint space, the joint limits as
   bounds, the objective OMPL's PathLengthOptimizationObjective, 5 s, fixed
   seeds), with the shapes grown by torpl's edge margin as torpl's own check
   grows them, and measures the effector's path along RRT*'s solution (and
   along it after OMPL's simplifySolution), at 0.1 degree steps.

Run:  /tmp/ompl-venv/bin/python tools/ompl/compare.py [--torpl BIN] [--time 5]
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
import tomllib

import fcl
import numpy as np
from scipy.interpolate import CubicSpline

from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.normpath(os.path.join(HERE, "..", ".."))
MILL_LATHE = os.path.join(REPO, "programs", "mill-lathe", "mill-lathe.cell.toml")

# tests/it/plan_scenes.rs: EXAMPLE_MOVES.
EXAMPLE_MOVES = [
    ("parking", "I", False),
    ("I", "A", True),
    ("A", "B", False),
    ("A", "B", True),
    ("B", "O", True),
    ("O", "A", False),
    ("A", "I", False),
    ("B", "I", False),
    ("O", "I", False),
]
WALL_MOVES = [("A", "E", False), ("A", "E", True)]
FINE = math.radians(0.1)


def wall_cell(step):
    """tests/it/plan_scenes.rs: cell_text(step, "parking", WALL)."""
    tolerance = 0.5 * math.radians(step) * (1.3 + 1.3 + 0.6)
    return f"""
name = "plan-test"
[[part]]
name = "p"
mass = 1
size = [0.08, 0.08, 0.12]
[[device]]
name = "I"
kind = "feeder"
position = [0.0, -0.9, 0.8]
[[device]]
name = "A"
kind = "machine"
position = [0.0, 0.9, 0.8]
tooling_time = 60
[[device]]
name = "O"
kind = "output"
position = [-0.9, 0.0, 0.8]
[[position]]
name = "parking"
position = [0.3, 0.0, 1.3]
[[position]]
name = "E"
position = [0.9, 0.0, 0.8]
[motion]
goal_tolerance = {tolerance!r}
[[obstacle]]
name = "wall"
[[obstacle.body]]
box = [0.1, 0.8, 2.0]
at = [0.53, 0.53, 1.0]
rpy_deg = [0, 0, -45]
[robot]
base_height = 0.5
link_radius = 0.04
pickup_time = 1
place_time = 1
parking = "parking"
[[robot.joint]]
min_deg = -180
max_deg = 180
step_deg = {step!r}
torque_max = 100
[[robot.joint]]
min_deg = -30
max_deg = 80
step_deg = {step!r}
torque_max = 200
[[robot.joint]]
min_deg = -160
max_deg = 160
step_deg = {step!r}
torque_max = 100
[[robot.link]]
length = 0.7
mass = 8
[[robot.link]]
length = 0.6
mass = 5
"""


def angle(table, key):
    if key + "_deg" in table:
        return math.radians(table[key + "_deg"])
    return table[key]


def rotation(rpy):
    r, p, y = rpy
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def body_object(body):
    if "box" not in body:
        raise SystemExit("only box bodies are modelled here")
    if "rpy_deg" in body:
        rpy = [math.radians(a) for a in body["rpy_deg"]]
    else:
        rpy = body.get("rpy", [0.0, 0.0, 0.0])
    tf = fcl.Transform(rotation(rpy), np.array(body.get("at", [0.0, 0.0, 0.0]), float))
    return fcl.CollisionObject(fcl.Box(*body["box"]), tf)


class Scene:
    """The arm and the scene of a cell, with FCL."""

    def __init__(self, cell):
        robot = cell["robot"]
        self.base = np.array([0.0, 0.0, robot["base_height"]])
        self.lengths = [link["length"] for link in robot["link"]]
        self.radius = robot["link_radius"]
        self.limits = [(angle(j, "min"), angle(j, "max")) for j in robot["joint"]]
        self.devices = {d["name"]: np.array(d["position"], float) for d in cell["device"]}
        self.positions = dict(self.devices)
        for p in cell.get("position", []):
            self.positions[p["name"]] = np.array(p["position"], float)
        self.bodies = []  # (device name or None, fcl object)
        for d in cell["device"]:
            for b in d.get("body", []):
                self.bodies.append((d["name"], body_object(b)))
        for o in cell.get("obstacle", []):
            for b in o.get("body", []):
                self.bodies.append((None, body_object(b)))
        parts = cell.get("part", [])
        self.part = max(parts, key=lambda p: p["mass"])["size"] if parts else None

    def skeleton(self, q):
        radial = np.array([math.cos(q[0]), math.sin(q[0]), 0.0])
        up = np.array([0.0, 0.0, 1.0])
        points = [self.base]
        phi = 0.0
        for k, length in enumerate(self.lengths):
            phi += q[k + 1]
            points.append(points[-1] + length * (math.cos(phi) * radial + math.sin(phi) * up))
        return points

    def effector(self, q):
        return self.skeleton(q)[-1]

    @staticmethod
    def capsule(a, b, r):
        axis = b - a
        length = float(np.linalg.norm(axis))
        z = axis / max(length, 1e-12)
        # A rotation taking +z to `z`.
        v = np.cross([0.0, 0.0, 1.0], z)
        c = float(z[2])
        if np.linalg.norm(v) < 1e-12:
            rot = np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
        else:
            vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
            rot = np.eye(3) + vx + vx @ vx / (1.0 + c)
        return fcl.CollisionObject(fcl.Capsule(r, length), fcl.Transform(rot, (a + b) / 2))

    def free(self, q, near, approach, margin, holding):
        """Whether configuration q is free: links and part grown by margin."""
        for i, (lo, hi) in enumerate(self.limits):
            if not lo - 1e-9 <= q[i] <= hi + 1e-9:
                return False
        p = self.skeleton(q)
        r = self.radius + margin
        eff = p[-1]
        links = [self.capsule(p[k], p[k + 1], r) for k in range(len(p) - 1)]
        la, lb = p[-2], p[-1]
        keep = 1.0 - approach / max(float(np.linalg.norm(lb - la)), 1e-12)
        short = self.capsule(la, la + keep * (lb - la), r) if keep > 0 else None
        part = None
        if holding and self.part is not None:
            half = [s / 2 + margin for s in self.part]
            rot = rotation([0.0, 0.0, q[0]])
            part = fcl.CollisionObject(fcl.Box(*[2 * h for h in half]), fcl.Transform(rot, eff))
        request = fcl.CollisionRequest()
        for owner, body in self.bodies:
            is_near = owner in near and np.linalg.norm(eff - self.devices[owner]) <= approach
            shapes = links[:-1] + ([short] if short is not None else []) if is_near else links
            if part is not None and not is_near:
                shapes = shapes + [part]
            for s in shapes:
                if fcl.collide(s, body, request, fcl.CollisionResult()):
                    return False
        if part is not None:
            for s in links[:-1]:
                if fcl.collide(s, part, request, fcl.CollisionResult()):
                    return False
        return True


def fine_points(a, b):
    steps = max(1, math.ceil(max(abs(y - x) for x, y in zip(a, b)) / FINE))
    return [[x + (y - x) * k / steps for x, y in zip(a, b)] for k in range(1, steps + 1)]


def polyline_effector(scene, states):
    length, last = 0.0, scene.effector(states[0])
    for a, b in zip(states, states[1:]):
        for q in fine_points(a, b):
            e = scene.effector(q)
            length += float(np.linalg.norm(e - last))
            last = e
    return length


def spline_points(waypoints):
    """The natural cubic spline through the waypoints by chord length, at
    points no joint moves more than FINE apart."""
    w = np.array(waypoints)
    if len(w) < 2:
        return [list(w[0])]
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(w, axis=0), axis=1))])
    spline = CubicSpline(s, w, bc_type="natural")
    # The slope bounds the joint motion between samples.
    dense = np.linspace(0.0, s[-1], 20001)
    slope = np.max(np.abs(spline(dense, 1)))
    count = max(2, math.ceil(s[-1] * slope / FINE) + 1)
    return [list(q) for q in spline(np.linspace(0.0, s[-1], count))]


def rrt_star(scene, start, goal, near, approach, margin, holding, seconds):
    n = len(start)
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for i, (lo, hi) in enumerate(scene.limits):
        bounds.setLow(i, lo)
        bounds.setHigh(i, hi)
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    checks = [0]

    def valid(s):
        checks[0] += 1
        return scene.free([s[i] for i in range(n)], near, approach, margin, holding)

    ss.setStateValidityChecker(valid)
    si = ss.getSpaceInformation()
    # At most 0.5 degree of joint motion between checks along an edge.
    si.setStateValidityCheckingResolution(math.radians(0.5) / space.getMaximumExtent())
    a, b = space.allocState(), space.allocState()
    for i in range(n):
        a[i], b[i] = start[i], goal[i]
    ss.setStartAndGoalStates(a, b, 1e-6)
    ss.getProblemDefinition().setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    ss.setPlanner(og.RRTstar(si))
    solved = ss.solve(seconds)
    if not ss.haveExactSolutionPath():
        return None, None, checks[0]
    path = ss.getSolutionPath()
    states = [[path.getState(k)[i] for i in range(n)] for k in range(path.getStateCount())]
    raw = polyline_effector(scene, states)
    ss.simplifySolution(1.0)
    path = ss.getSolutionPath()
    path.interpolate()
    simple = [[path.getState(k)[i] for i in range(n)] for k in range(path.getStateCount())]
    del solved
    return raw, polyline_effector(scene, simple), checks[0]


def torpl_plan(binary, cell_path, frm, to, holding):
    cmd = [binary, "plan", cell_path, "--from", frm, "--to", to, "--format", "json", "--no-cache"]
    if holding:
        cmd.append("--holding")
    out = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if out.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)}: {out.stderr}")
    return json.loads(out.stdout)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--torpl", default=os.environ.get("TORPL", os.path.join(REPO, "target", "release", "torpl")))
    ap.add_argument("--time", type=float, default=5.0, help="RRT*'s time per seed (s)")
    ap.add_argument("--runs", type=int, default=3, help="RRT* runs per move; the best counts")
    ap.add_argument("--seed", type=int, default=1992, help="OMPL's seed, set once for the whole run")
    ap.add_argument("--json", help="write the table as JSON here")
    args = ap.parse_args()
    ou.setLogLevel(ou.LOG_ERROR)
    # OMPL takes a seed only before its first random number: one seed for the
    # whole run, so that the same command gives the same table.
    ou.RNG.setSeed(args.seed)

    problems = [("mill-lathe", MILL_LATHE, m) for m in EXAMPLE_MOVES]
    tmp = tempfile.mkdtemp()
    for step in (1.0, 2.0, 3.0):
        path = os.path.join(tmp, f"wall-{step:g}.cell.toml")
        with open(path, "w") as f:
            f.write(wall_cell(step))
        problems += [(f"wall {step:g} deg", path, m) for m in WALL_MOVES]

    rows = []
    print(f"{'scene':<12} {'move':<18} {'A*':>7} {'torpl':>7} {'RRT*':>7} {'+simp':>7}  free")
    for label, cell_path, (frm, to, holding) in problems:
        with open(cell_path, "rb") as f:
            cell = tomllib.load(f)
        scene = Scene(cell)
        plan = torpl_plan(args.torpl, cell_path, frm, to, holding)
        t = plan["trajectory"]
        approach = plan["planner"]["approach_radius"]
        margin = plan["planner"]["edge_margin"]
        near = {d for d in (frm, to) if d in scene.devices}
        start, goal = t["waypoints"][0], t["waypoints"][-1]
        torpl_len = polyline_effector(scene, spline_points(t["waypoints"]))
        free = all(scene.free(q, near, approach, 0.0, holding) for q in spline_points(t["waypoints"]))
        best_raw, best_simple, checks = math.inf, math.inf, 0
        started = time.time()
        for _ in range(args.runs):
            raw, simple, c = rrt_star(scene, start, goal, near, approach, margin, holding, args.time)
            checks += c
            if raw is not None:
                best_raw, best_simple = min(best_raw, raw), min(best_simple, simple)
        move = f"{frm} -> {to}{' holding' if holding else ''}"
        print(
            f"{label:<12} {move:<18} {plan['path']['effector_length']:7.3f} {torpl_len:7.3f} "
            f"{best_raw:7.3f} {best_simple:7.3f}  {'yes' if free else 'NO'}   ({checks / args.runs:.0f} checks per run, {time.time() - started:.0f} s)",
            flush=True,
        )
        rows.append(
            {
                "scene": label,
                "move": move,
                "astar_effector_m": plan["path"]["effector_length"],
                "torpl_effector_m": torpl_len,
                "torpl_reported_m": t["effector_length"],
                "rrt_star_m": best_raw,
                "rrt_star_simplified_m": best_simple,
                "torpl_free_at_0_1_deg": free,
                "rrt_star_checks_per_run": checks / args.runs,
            }
        )
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)
    if not all(r["torpl_free_at_0_1_deg"] for r in rows):
        sys.exit(1)


if __name__ == "__main__":
    main()
