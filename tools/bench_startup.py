#!/usr/bin/env python3
"""Benchmark: startup time and memory vs chart size.

For each size N, a fresh process builds an N x N chart of 5 m cells with round islets
covering about 9 % of the water (marked one by one, as a scenario's ``obstacle_circles``
are), then does what the daemon does before its first setpoint: the planner's ``prepare()``
for a goal in the far corner (the escape's distance field) and the first ``plan()`` (which
builds the distance transform of the rocks). Printed per size:

* ``mark``: marking the islets;
* ``prepare``: the distance field of one goal (compiled Dijkstra, ``planners.distance_field``);
* ``first plan``: the first step, with the distance transform;
* ``startup``: the sum, from an empty chart to the first setpoint;
* ``peak MB``: the process's high-water resident memory, and ``+MB`` over the process
  after its imports (Python, numpy, scipy and numba themselves take about 100 MB).

The compiled kernels are loaded from numba's cache before the clock starts, as the daemon
loads them before it listens (``usv_guidance.warm``; a fresh install compiles them once, 12 s
here, on first use).

    python tools/bench_startup.py [--sizes 200 500 1000 2000]

Target (issue 11): under 1 s and under 300 MB at 2000 x 2000.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time

CELL_M = 5.0


def _status_mb(key: str) -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(key + ":"):
                return int(line.split()[1]) / 1024.0
    return math.nan


def one(size: int) -> dict:
    import numpy as np

    from usv_guidance.grid import OccupancyGrid
    from usv_guidance.messages import OwnShip
    from usv_guidance.planners import PlannerConfig, make_planner
    from usv_guidance.warm import warm

    warm()   # load the compiled kernels, as the daemon does before it listens
    base_mb = _status_mb("VmRSS")
    rng = np.random.default_rng(size)
    t0 = time.perf_counter()
    grid = OccupancyGrid(size, size, cell_size_m=CELL_M)
    span = size * CELL_M
    for _ in range(max(1, int(0.09 * size * size / (math.pi * 100.0)))):
        grid.mark_circle(rng.uniform(0, span, 2), float(rng.uniform(5, 15)) * CELL_M)
    grid.occupied[:3, :3] = False
    grid.occupied[-3:, -3:] = False
    grid = OccupancyGrid.from_array(grid.occupied, CELL_M)
    t1 = time.perf_counter()
    planner = make_planner("lsda-apf", grid, PlannerConfig())
    goal = (span - 1.5 * CELL_M, span - 1.5 * CELL_M)
    planner.prepare([goal])
    t2 = time.perf_counter()
    planner.plan(OwnShip(1.5 * CELL_M, 1.5 * CELL_M, 45.0, 3.0, 0.0), goal, 3.0, ())
    t3 = time.perf_counter()
    return {"size": size, "mark_s": t1 - t0, "prepare_s": t2 - t1, "plan_s": t3 - t2, "startup_s": t3 - t0,
            "peak_mb": _status_mb("VmHWM"), "added_mb": _status_mb("VmHWM") - base_mb,
            "occupied": float(grid.occupied.mean())}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[200, 500, 1000, 2000])
    ap.add_argument("--one", type=int, help=argparse.SUPPRESS)   # a child: one size, JSON out
    args = ap.parse_args()
    if args.one:
        print(json.dumps(one(args.one)))
        return 0
    print(f"{'chart':>11} {'water':>6} {'mark':>7} {'prepare':>8} {'first plan':>10} {'startup':>8} {'peak MB':>8} {'+MB':>6}")
    for size in args.sizes:
        out = subprocess.run([sys.executable, __file__, "--one", str(size)], capture_output=True, text=True, check=True)
        r = json.loads(out.stdout.strip().splitlines()[-1])
        print(f"{size:>5} x {size:<5} {1 - r['occupied']:>5.0%} {r['mark_s']:>6.2f}s {r['prepare_s']:>7.2f}s "
              f"{r['plan_s']:>9.2f}s {r['startup_s']:>7.2f}s {r['peak_mb']:>8.0f} {r['added_mb']:>6.0f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
