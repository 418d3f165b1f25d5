#!/usr/bin/env python3
"""torpl's line simulation against the plain-Python yardstick of
../shared/bench (line_sim.py, a heapq event loop), on the same line and the
same number of parts, as whole processes, side by side.

It writes the scenario's cell (make_cell.py: every move overridden), lets
`torpl synth --policy nearest` write the program, runs both simulations
`--repeat` times, alternating, and prints

- that the two agree: makespan, cycle time, every machine's state fractions,
  the robot's time split and the flow-time split, compared exactly (the
  scenario's times are dyadic, so the sums are exact in both);
- each one's best and median CPU time (user + system) and wall time, and
  its parts per second of CPU, with torpl's ratio to Python.

Usage: compare.py [--torpl target/release/torpl] [--details 100000]
                  [--repeat 3] [SCENARIO.json]
It exits 1 if the two disagree. It needs Python 3.10 or later.
"""
import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
BENCH = os.path.join(os.path.dirname(REPO), "shared", "bench")


def timed(argv: list[str]) -> tuple[bytes, float, float]:
    """Runs argv to its end: its standard output, CPU seconds and wall seconds."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    out = subprocess.run(argv, check=True, capture_output=True).stdout
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return out, cpu, wall


def agree(py: dict, rs: dict) -> list[str]:
    """The fields where the two simulations differ."""
    wrong = []

    def same(what, a, b):
        if a != b:
            wrong.append(f"{what}: line_sim.py {a!r}, torpl {b!r}")

    same("parts", py["details"], rs["details_completed"])
    same("makespan", py["makespan"], rs["sim_time"])
    same("cycle time", py["cycle_time"], rs["cycle_time"])
    same("cycle period (parts)", py["cycle_period_parts"], rs["cycle_period"])
    machines = rs["devices"][1:-1]
    same("machines", len(py["machines"]), len(machines))
    for m, d in zip(py["machines"], machines):
        for a, b in [("A", "free"), ("B", "ready"), ("C", "working")]:
            same(f"M{m['index']} {a}", m[a], d[b])
    for k in ["move_empty", "move_holding", "pickup", "place", "idle"]:
        same(f"robot {k}", py["robot"][k], rs["robot"][k])
    for k in ["mean", "processing", "transfer", "waiting", "steady_mean"]:
        same(f"flow time {k}", py["flow_time"][k], rs["flow_time"][k])
    return wrong


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario", nargs="?", default=os.path.join(BENCH, "line_n8_asym.json"))
    ap.add_argument("--torpl", default=os.path.join(REPO, "target", "release", "torpl"))
    ap.add_argument("--details", type=int, default=100_000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()

    work = tempfile.mkdtemp(prefix="torpl-line-sim-")
    cell = os.path.join(work, "line.cell.toml")
    program = os.path.join(work, "line.torpl")
    with open(cell, "w") as f:
        subprocess.run([sys.executable, os.path.join(HERE, "make_cell.py"), args.scenario], check=True, stdout=f)
    subprocess.run([args.torpl, "synth", "--policy", "nearest", cell, "-o", program], check=True)

    python = [sys.executable, os.path.join(BENCH, "line_sim.py"), args.scenario,
              "--details", str(args.details), "--no-times"]
    torpl = [args.torpl, "run", program, "--details", str(args.details),
             "--format", "json", "--no-parts", "--no-cache"]
    runs = {"line_sim.py": [], "torpl": []}
    outputs = {}
    for _ in range(args.repeat):
        for name, argv in [("line_sim.py", python), ("torpl", torpl)]:
            out, cpu, wall = timed(argv)
            runs[name].append((cpu, wall))
            outputs[name] = json.loads(out)

    wrong = agree(outputs["line_sim.py"], outputs["torpl"])
    load = os.getloadavg()[0]
    print(f"scenario {os.path.basename(args.scenario)}, {args.details} parts, "
          f"{args.repeat} runs each, load average {load:.2f}")
    if wrong:
        print("the simulations DISAGREE:")
        for w in wrong:
            print(f"  {w}")
        return 1
    print("the simulations agree on the makespan, cycle time, machine states, "
          "robot times and flow times, exactly")
    best = {}
    for name, rs in runs.items():
        cpu = sorted(c for c, _ in rs)
        wall = sorted(w for _, w in rs)
        best[name] = cpu[0]
        print(f"{name:12} CPU best {cpu[0]:7.3f} s, median {statistics.median(cpu):7.3f} s; "
              f"wall median {statistics.median(wall):7.3f} s; "
              f"{args.details / cpu[0]:12.0f} parts per CPU second")
    print(f"torpl / line_sim.py: {best['line_sim.py'] / best['torpl']:.1f}x the parts per CPU second (best runs)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
