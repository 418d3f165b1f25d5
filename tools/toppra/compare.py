#!/usr/bin/env python3
"""Compare torpl's time-optimal move durations with TOPP-RA's.

For every move of the mill-lathe example this script

1. runs `torpl plan CELL --from P --to Q [--holding] --criterion time
   --format json` on a copy of the cell with every joint's viscous friction
   set to 0 (TOPP-RA's torque constraint cannot express R q', see README);
2. checks a numpy port of torpl's inverse dynamics (src/plan/dynamics.rs,
   eq. 55) against the `torque` of every sample torpl prints, for the
   friction-free run and for a run on the original cell (friction included);
3. rebuilds torpl's path, the natural cubic spline through its waypoints
   parametrised by chord length, as a TOPP-RA geometric path, checks it
   against the samples' q, and
4. solves the same problem (|u_i| <= torque_max_i, |q'_i| <= velocity_max_i,
   at rest at both ends) with toppra.algorithm.TOPPRA, solver "seidel",
   parametrizer "ParametrizeConstAccel", on grids of 401 (torpl's 400
   segments) and finer, and prints the durations side by side.

Run:  /tmp/toppra-venv/bin/python tools/toppra/compare.py [--torpl BIN] [--cell CELL]
"""

import argparse
import importlib.metadata
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time
import tomllib

import numpy as np
from scipy.interpolate import CubicSpline

import toppra
import toppra.algorithm as algo
import toppra.constraint as constraint
from toppra.interpolator import AbstractGeometricPath

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.normpath(os.path.join(HERE, "..", ".."))
DEFAULT_CELL = os.path.join(REPO, "programs", "mill-lathe", "mill-lathe.cell.toml")

MOVES = [
    ("parking", "I", False),
    ("I", "A", True),
    ("A", "B", False),
    ("A", "B", True),
    ("B", "O", True),
    ("O", "A", False),
    ("B", "I", False),
    ("A", "I", False),
]

GRAVITY = 9.81
FINE_GRIDS = [2001, 5001]  # gridpoints; the last one is "fine" in the table
COARSE_GRID = 401  # torpl's 400 segments


# --------------------------------------------------------------------------
# The dynamics: a batched numpy port of src/plan/dynamics.rs (eq. 55)
#   M(q) q'' + N(q, q') q' + R q' + G(q) = U
# --------------------------------------------------------------------------


class Arm:
    def __init__(self, robot, payload):
        self.base_height = robot["base_height"]
        self.lengths = [l["length"] for l in robot["links"]]
        self.masses = [l["mass"] for l in robot["links"]]
        self.com = [l["com"] for l in robot["links"]]
        self.inertia = [l["inertia"] for l in robot["links"]]
        self.rotor = np.array([j.get("rotor_inertia", 0.0) or 0.0 for j in robot["joints"]])
        self.friction = np.array([j.get("friction", 0.0) or 0.0 for j in robot["joints"]])
        self.torque_max = np.array([j["torque_max"] for j in robot["joints"]])
        self.velocity_max = np.array(
            [j["velocity_max"] if j.get("velocity_max") is not None else np.inf for j in robot["joints"]]
        )
        self.payload = payload
        self.n = len(self.lengths) + 1
        assert self.n == len(robot["joints"])

    def _jacobian(self, q, phi, link, along):
        """Jacobian (B, 3, n) of the point `along` metres out on `link` (0-based)."""
        B, n = q.shape
        seg = [self.lengths[j] if j < link else along for j in range(link + 1)]
        cph, sph = np.cos(phi), np.sin(phi)
        rho = sum(seg[j] * cph[:, j] for j in range(link + 1))
        s1, c1 = np.sin(q[:, 0]), np.cos(q[:, 0])
        jac = np.zeros((B, 3, n))
        jac[:, 0, 0] = -rho * s1
        jac[:, 1, 0] = rho * c1
        for k in range(1, n):
            first = k - 1
            if first > link:
                break
            drho = sum(-seg[j] * sph[:, j] for j in range(first, link + 1))
            dz = sum(seg[j] * cph[:, j] for j in range(first, link + 1))
            jac[:, 0, k] = drho * c1
            jac[:, 1, k] = drho * s1
            jac[:, 2, k] = dz
        return jac

    def mass_matrix(self, q):
        q = np.atleast_2d(q)
        B, n = q.shape
        phi = np.cumsum(q[:, 1:], axis=1)  # link elevations
        m = np.broadcast_to(np.diag(self.rotor), (B, n, n)).copy()
        for i in range(len(self.lengths)):
            j = self._jacobian(q, phi, i, self.com[i] * self.lengths[i])
            m += self.masses[i] * np.einsum("bki,bkj->bij", j, j)
            if self.inertia[i] > 0.0:
                m[:, 1 : i + 2, 1 : i + 2] += self.inertia[i]
                m[:, 0, 0] += self.inertia[i] * np.cos(phi[:, i]) ** 2
        if self.payload > 0.0:
            last = len(self.lengths) - 1
            j = self._jacobian(q, phi, last, self.lengths[last])
            m += self.payload * np.einsum("bki,bkj->bij", j, j)
        return m

    def gravity(self, q):
        q = np.atleast_2d(q)
        phi = np.cumsum(q[:, 1:], axis=1)
        g = np.zeros(q.shape)
        for i in range(len(self.lengths)):
            j = self._jacobian(q, phi, i, self.com[i] * self.lengths[i])
            g += self.masses[i] * GRAVITY * j[:, 2, :]
        if self.payload > 0.0:
            last = len(self.lengths) - 1
            j = self._jacobian(q, phi, last, self.lengths[last])
            g += self.payload * GRAVITY * j[:, 2, :]
        return g

    def coriolis(self, q, qd):
        """N(q, q') q' = M' q' - 1/2 d(q'^T M q')/dq, central differences
        with h = 1e-6 exactly as torpl does."""
        q, qd = np.atleast_2d(q), np.atleast_2d(qd)
        h = 1e-6
        mdot = (self.mass_matrix(q + h * qd) - self.mass_matrix(q - h * qd)) / (2 * h)
        out = np.einsum("bij,bj->bi", mdot, qd)
        for k in range(self.n):
            e = np.zeros(self.n)
            e[k] = 1.0
            plus = np.einsum("bi,bij,bj->b", qd, self.mass_matrix(q + h * e), qd)
            minus = np.einsum("bi,bij,bj->b", qd, self.mass_matrix(q - h * e), qd)
            out[:, k] -= 0.5 * (plus - minus) / (2 * h)
        return out

    def inverse(self, q, qd, qdd, friction=True):
        """U for (q, q', q''), batched over the first axis."""
        q, qd, qdd = np.atleast_2d(q), np.atleast_2d(qd), np.atleast_2d(qdd)
        u = np.einsum("bij,bj->bi", self.mass_matrix(q), qdd) + self.coriolis(q, qd) + self.gravity(q)
        if friction:
            u = u + self.friction * qd
        return u


class BatchedTorqueConstraint(constraint.JointTorqueConstraint):
    """toppra's JointTorqueConstraint with its a, b, c computed in one batched
    call per term (same formulas as toppra's compute_constraint_params:
    c = ID(p, 0, 0), a = ID(p, 0, p') - c, b = ID(p, p', p'') - c), so that the
    Python inverse dynamics does not dominate TOPP-RA's wall time."""

    def __init__(self, arm, tau_lim):
        super().__init__(None, tau_lim, np.zeros(arm.n))
        self.arm = arm

    def compute_constraint_params(self, path, gridpoints):
        dof = path.dof
        p, ps, pss = path.eval(gridpoints), path.evald(gridpoints), path.evaldd(gridpoints)
        zero = np.zeros_like(p)
        c = self.arm.inverse(p, zero, zero, friction=False)
        a = self.arm.inverse(p, zero, ps, friction=False) - c
        b = self.arm.inverse(p, ps, pss, friction=False) - c
        F = np.vstack([np.eye(dof), -np.eye(dof)])
        g = np.concatenate([self.tau_lim[:, 1], -self.tau_lim[:, 0]])
        return a, b, c, F, g, None, None


class ViscousTorqueConstraint(BatchedTorqueConstraint):
    """Option (b): torques with torpl's viscous friction R q' = R p'(s) s'.
    The term is linear in s', not in (s'', s'^2), so TOPP-RA's linear
    constraint cannot hold it exactly; we freeze s' at the previous
    iteration's profile, sd_prev (one value per grid point), and put
    R p'(s) sd_prev(s) into c(s). Iterated to a fixed point, the constraint
    holds exactly at the grid points for the profile it produces."""

    def __init__(self, arm, tau_lim, sd_prev):
        super().__init__(arm, tau_lim)
        self.sd_prev = np.asarray(sd_prev)

    def compute_constraint_params(self, path, gridpoints):
        a, b, c, F, g, _, _ = super().compute_constraint_params(path, gridpoints)
        c = c + self.arm.friction * path.evald(gridpoints) * self.sd_prev[:, None]
        return a, b, c, F, g, None, None


def run_toppra_viscous(arm, path, gridpoints, tol=1e-10, max_iter=40):
    """Fixed-point iteration of option (b); returns (duration, iterations,
    total ms of all the iterations)."""
    tau = np.stack([-arm.torque_max, arm.torque_max], axis=1)
    vel = np.stack([-arm.velocity_max, arm.velocity_max], axis=1)
    grid = np.linspace(path.path_interval[0], path.path_interval[1], gridpoints)
    sd = np.zeros(gridpoints)
    dur_prev, t0 = math.nan, time.perf_counter()
    for it in range(1, max_iter + 1):
        instance = algo.TOPPRA(
            [constraint.JointVelocityConstraint(vel), ViscousTorqueConstraint(arm, tau, sd)],
            path, gridpoints=grid, solver_wrapper="seidel", parametrizer="ParametrizeConstAccel",
        )
        traj = instance.compute_trajectory(0.0, 0.0)
        if traj is None:
            return math.nan, it, (time.perf_counter() - t0) * 1e3
        dur, sd = float(traj.duration), np.array(instance.problem_data.sd_vec)
        if abs(dur - dur_prev) < tol * dur:
            break
        dur_prev = dur
    return dur, it, (time.perf_counter() - t0) * 1e3


# --------------------------------------------------------------------------
# The path: torpl's natural cubic spline through the waypoints, chord length
# --------------------------------------------------------------------------


class NaturalChordSpline(AbstractGeometricPath):
    """q(s) = natural cubic spline per joint through the waypoints, s = the
    cumulative Euclidean joint-space distance between waypoints."""

    def __init__(self, waypoints):
        w = np.asarray(waypoints, dtype=float)
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(w, axis=0), axis=1))])
        self.s_knots, self._waypoints = s, w
        self.cspl = CubicSpline(s, w, bc_type="natural", axis=0)
        self.d1, self.d2 = self.cspl.derivative(1), self.cspl.derivative(2)

    def __call__(self, path_positions, order=0):
        f = (self.cspl, self.d1, self.d2)[order]
        return f(path_positions)

    @property
    def dof(self):
        return self._waypoints.shape[1]

    @property
    def path_interval(self):
        return np.array([self.s_knots[0], self.s_knots[-1]])

    @property
    def waypoints(self):
        return self.s_knots, self._waypoints

    @property
    def duration(self):
        return self.s_knots[-1]


# --------------------------------------------------------------------------


def torpl_plan(binary, cell, frm, to, holding):
    cmd = [binary, "plan", cell, "--from", frm, "--to", to, "--criterion", "time", "--format", "json"]
    if holding:
        cmd.append("--holding")
    t0 = time.perf_counter()
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    wall = time.perf_counter() - t0
    return json.loads(out), wall


def check_dynamics(arm, samples):
    """Max relative error of our ID against torpl's torque over the samples."""
    q = np.array([s["q"] for s in samples])
    qd = np.array([s["qd"] for s in samples])
    qdd = np.array([s["qdd"] for s in samples])
    u = np.array([s["torque"] for s in samples])
    ours = arm.inverse(q, qd, qdd)
    err = np.abs(ours - u) / np.maximum(np.abs(u), 1.0)  # relative, floor 1 N m
    return err.max(), np.abs(ours - u).max()


def check_path(path, samples):
    s = np.array([x["s"] for x in samples])
    sd = np.array([x["sdot"] for x in samples])
    q = np.array([x["q"] for x in samples])
    qd = np.array([x["qd"] for x in samples])
    return np.abs(path(s) - q).max(), np.abs(path(s, 1) * sd[:, None] - qd).max()


def run_toppra(arm, path, gridpoints, batched=True):
    tau = np.stack([-arm.torque_max, arm.torque_max], axis=1)
    vel = np.stack([-arm.velocity_max, arm.velocity_max], axis=1)
    if batched:
        pc_tau = BatchedTorqueConstraint(arm, tau)
    else:  # toppra's own constraint with a per-point inverse dynamics
        pc_tau = constraint.JointTorqueConstraint(
            lambda q, qd, qdd: arm.inverse(q, qd, qdd, friction=False)[0], tau, np.zeros(arm.n)
        )
    pc_vel = constraint.JointVelocityConstraint(vel)
    grid = np.linspace(path.path_interval[0], path.path_interval[1], gridpoints)
    t0 = time.perf_counter()
    # The constructor builds the solver wrapper, which evaluates the
    # constraints' a, b, c, F, g along the grid (the inverse dynamics).
    instance = algo.TOPPRA(
        [pc_vel, pc_tau], path, gridpoints=grid, solver_wrapper="seidel",
        parametrizer="ParametrizeConstAccel",
    )
    t1 = time.perf_counter()
    traj = instance.compute_trajectory(0.0, 0.0)
    t2 = time.perf_counter()
    dur = math.nan if traj is None else float(traj.duration)
    run_toppra.last = (grid, instance.problem_data.sd_vec)
    return dur, t2 - t1, t1 - t0


def midpoint_overshoot(arm, path, s, sd):
    """Both planners enforce the limits at the grid points only. Between them
    the profile is constant s'' per segment (sdot^2 linear in s): evaluate the
    torques and velocities at every segment's midpoint and return the worst
    max_i |u_i| / torque_max_i and |q'_i| / velocity_max_i found there."""
    s, x = np.asarray(s), np.asarray(sd) ** 2
    ds = np.diff(s)
    u = np.diff(x) / (2 * ds)
    sm, xm = 0.5 * (s[:-1] + s[1:]), 0.5 * (x[:-1] + x[1:])
    q, qs, qss = path(sm), path(sm, 1), path(sm, 2)
    sdm = np.sqrt(np.maximum(xm, 0.0))
    qd = qs * sdm[:, None]
    qdd = qs * u[:, None] + qss * xm[:, None]
    tau = arm.inverse(q, qd, qdd)
    return (np.abs(tau) / arm.torque_max).max(), (np.abs(qd) / arm.velocity_max).max()


def write_frictionless(cell):
    text = open(cell).read()
    text2, count = re.subn(r"(?m)^(\s*friction\s*=\s*)[0-9.eE+-]+", r"\g<1>0.0", text)
    # keep relative includes working if any: write next to nothing, /tmp
    fd, out = tempfile.mkstemp(prefix="mill-lathe-nofriction-", suffix=".cell.toml", dir="/tmp")
    with os.fdopen(fd, "w") as f:
        f.write(text2)
    return out, count


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--torpl", default=os.environ.get("TORPL", "/tmp/torpl-bin/torpl"))
    ap.add_argument("--cell", default=DEFAULT_CELL)
    ap.add_argument("--json", help="write the results here as JSON")
    args = ap.parse_args()

    cell = tomllib.load(open(args.cell, "rb"))
    payload = max(p["mass"] for p in cell.get("part", []))
    nofric, count = write_frictionless(args.cell)
    print(f"toppra {importlib.metadata.version('toppra')}, numpy {np.__version__}; "
          f"cell {args.cell}; payload {payload} kg; frictionless copy {nofric} ({count} joints)")

    rows = []
    worst_id = 0.0
    worst_id_abs = 0.0
    for frm, to, holding in MOVES:
        name = f"{frm}->{to}{' (holding)' if holding else ''}"
        # friction included: only for the inverse-dynamics check
        d_f, _ = torpl_plan(args.torpl, args.cell, frm, to, holding)
        arm_f = Arm(d_f["robot"], payload if holding else 0.0)
        e_f, a_f = check_dynamics(arm_f, d_f["trajectory"]["samples"])
        # friction-free: the comparison
        d, wall = torpl_plan(args.torpl, nofric, frm, to, holding)
        arm = Arm(d["robot"], payload if holding else 0.0)
        assert not arm.friction.any()
        tr = d["trajectory"]
        e_0, a_0 = check_dynamics(arm, tr["samples"])
        worst_id = max(worst_id, e_f, e_0)
        worst_id_abs = max(worst_id_abs, a_f, a_0)
        path = NaturalChordSpline(tr["waypoints"])
        perr, verr = check_path(path, tr["samples"])
        # same waypoints with and without friction?  (the A* path does not
        # depend on dynamics; the smoothing might)
        same_path = np.allclose(d_f["trajectory"]["waypoints"], tr["waypoints"])

        row = dict(move=name, waypoints=len(tr["waypoints"]), s_max=float(path.s_knots[-1]),
                   torpl_s=tr["duration"], torpl_friction_s=d_f["trajectory"]["duration"],
                   torpl_plan_ms=tr["plan_ms"], torpl_path_plan_ms=d["path"]["plan_ms"],
                   torpl_wall_ms=wall * 1e3, verified=tr.get("verified"),
                   id_rel_err=max(e_f, e_0), path_q_err=perr, path_qd_err=verr,
                   same_waypoints_with_friction=bool(same_path))
        row["torpl_mid_torque"], row["torpl_mid_vel"] = midpoint_overshoot(
            arm, path, [x["s"] for x in tr["samples"]], [x["sdot"] for x in tr["samples"]])
        for g in [COARSE_GRID] + FINE_GRIDS:
            dur, tw, setup = run_toppra(arm, path, g)
            row[f"toppra_{g}_mid_torque"], row[f"toppra_{g}_mid_vel"] = midpoint_overshoot(arm, path, *run_toppra.last)
            row[f"toppra_{g}_s"], row[f"toppra_{g}_ms"] = dur, tw * 1e3
            row[f"toppra_{g}_setup_ms"] = setup * 1e3
        # option (b): viscous friction included, against torpl on the original cell
        path_f = NaturalChordSpline(d_f["trajectory"]["waypoints"])
        for g in (COARSE_GRID, FINE_GRIDS[-1]):
            dur, its, ms = run_toppra_viscous(arm_f, path_f, g)
            row[f"visc_{g}_s"], row[f"visc_{g}_iter"], row[f"visc_{g}_ms"] = dur, its, ms
        # cross-check toppra's stock JointTorqueConstraint (per-point ID) once
        dur, tw, setup = run_toppra(arm, path, COARSE_GRID, batched=False)
        row["toppra_stock_401_s"], row["toppra_stock_401_ms"] = dur, (tw + setup) * 1e3
        rows.append(row)
        print(f"  {name}: torpl {tr['duration']:.5f} s, toppra {row[f'toppra_{FINE_GRIDS[-1]}_s']:.5f} s, "
              f"ID err {row['id_rel_err']:.1e}, path err {perr:.1e}/{verr:.1e}", flush=True)

    fine = FINE_GRIDS[-1]
    print()
    print(f"max inverse-dynamics error vs torpl's sample torques: {worst_id:.2e} relative "
          f"(|err| / max(|u|, 1 N m)), {worst_id_abs:.2e} N m absolute")
    print()
    hdr = (f"| move | wp | torpl s | TOPP-RA s ({fine}) | diff % | TOPP-RA s ({FINE_GRIDS[0]}) | "
           f"TOPP-RA s ({COARSE_GRID}) | torpl vs {COARSE_GRID} % | torpl plan_ms | "
           f"TOPP-RA ms ({fine}) solve + setup | TOPP-RA ms ({COARSE_GRID}) solve + setup |")
    print(hdr)
    print("|" + "|".join(["---"] * (hdr.count("|") - 1)) + "|")
    for r in rows:
        t, f, c = r["torpl_s"], r[f"toppra_{fine}_s"], r[f"toppra_{COARSE_GRID}_s"]
        print(f"| {r['move']} | {r['waypoints']} | {t:.5f} | {f:.5f} | {100 * (t - f) / f:+.3f} | "
              f"{r[f'toppra_{FINE_GRIDS[0]}_s']:.5f} | {c:.5f} | {100 * (t - c) / c:+.4f} | "
              f"{r['torpl_plan_ms']:.1f} | {r[f'toppra_{fine}_ms']:.1f} + {r[f'toppra_{fine}_setup_ms']:.1f} | "
              f"{r[f'toppra_{COARSE_GRID}_ms']:.1f} + {r[f'toppra_{COARSE_GRID}_setup_ms']:.1f} |")
    print()
    print("stock JointTorqueConstraint at 401 vs batched: max |diff| "
          f"{max(abs(r['toppra_stock_401_s'] - r['toppra_401_s']) for r in rows):.2e} s; "
          "stock ms: " + ", ".join(f"{r['toppra_stock_401_ms']:.0f}" for r in rows))
    print()
    print("option (b), viscous friction kept (original cell), TOPP-RA by fixed-point iteration on s':")
    hdr = (f"| move | torpl s | TOPP-RA s ({fine}) | diff % | TOPP-RA s ({COARSE_GRID}) | torpl vs {COARSE_GRID} % "
           f"| iterations ({fine}) | TOPP-RA ms ({fine}, all iterations) |")
    print(hdr)
    print("|" + "|".join(["---"] * (hdr.count("|") - 1)) + "|")
    for r in rows:
        t, f, c = r["torpl_friction_s"], r[f"visc_{fine}_s"], r[f"visc_{COARSE_GRID}_s"]
        print(f"| {r['move']} | {t:.5f} | {f:.5f} | {100 * (t - f) / f:+.3f} | {c:.5f} | "
              f"{100 * (t - c) / c:+.4f} | {r[f'visc_{fine}_iter']} | {r[f'visc_{fine}_ms']:.0f} |")
    print()
    for key, label in [("torpl", "torpl"), (f"toppra_{COARSE_GRID}", f"TOPP-RA {COARSE_GRID}"),
                       (f"toppra_{fine}", f"TOPP-RA {fine}")]:
        print(f"{label}: worst mid-segment |u|/u_max {max(r[key + '_mid_torque'] for r in rows):.5f}, "
              f"|qd|/v_max {max(r[key + '_mid_vel'] for r in rows):.5f}")
    print("torpl process wall ms (friction-free cell; includes start-up and the A* path): "
          + ", ".join(f"{r['torpl_wall_ms']:.0f}" for r in rows))
    print("max path errors (q rad, qd rad/s): "
          f"{max(r['path_q_err'] for r in rows):.1e}, {max(r['path_qd_err'] for r in rows):.1e}")
    if args.json:
        json.dump(dict(rows=rows, id_rel_err=worst_id, id_abs_err=worst_id_abs), open(args.json, "w"), indent=1)
    os.unlink(nofric)


if __name__ == "__main__":
    main()
