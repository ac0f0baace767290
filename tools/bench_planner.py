#!/usr/bin/env python3
"""Benchmark: LSDA-APF planner step time vs grid size and vessel count.

Each case is a square chart of 5 m cells with islands (seeded random discs
covering about 8 % of the water) and a crowded fairway: the own ship sails
from the south-west corner to the north-east corner while N other ships cross
and meet it on straight courses, so the steps include open water, rocks
within rho0, escapes and COLREGS encounters as a real passage does. The time
is one ``plan()`` call, measured on every step of the passage (up to
``--steps``), median and 90th percentile. The distance transform and the goal's
distance field are built once per chart and goal, before the first step, and
are not in the step time.

    python tools/bench_planner.py [--steps 300] [--sizes 20 50 100 200 400] [--vessels 1 5 20 50]

Target: median <= 100 us at 200 x 200 with 20 vessels.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from usv_guidance.grid import OccupancyGrid
from usv_guidance.kinematics import KinematicState, step
from usv_guidance.messages import OwnShip, Target
from usv_guidance.planners import PlannerConfig, make_planner

CELL_M = 5.0
SPEED_MPS = 3.0


def chart(size: int, seed: int) -> OccupancyGrid:
    rng = np.random.default_rng(seed)
    grid = OccupancyGrid(size, size, cell_size_m=CELL_M)
    water = size * size
    while grid.occupied.sum() < 0.08 * water:
        c = rng.uniform(0, size * CELL_M, 2)
        grid.mark_circle(c, rng.uniform(1.0, max(1.5, size / 25)) * CELL_M)
    occ = grid.occupied.copy()
    occ[:4, :4] = False
    occ[-4:, -4:] = False
    return OccupancyGrid.from_array(occ, CELL_M)


def traffic(size: int, n: int, seed: int) -> list[list[float]]:
    """[east, north, cog, sog] of ships that cross the diagonal at random points."""
    rng = np.random.default_rng(seed + 7)
    out = []
    span = size * CELL_M
    for _ in range(n):
        meet = rng.uniform(0.1, 0.9) * span
        cog = rng.uniform(0, 360)
        sog = rng.uniform(1.0, 4.0)
        t_meet = meet * math.sqrt(2) / SPEED_MPS  # when the own ship gets there
        e = meet - sog * t_meet * math.sin(math.radians(cog))
        n_ = meet - sog * t_meet * math.cos(math.radians(cog))
        out.append([e, n_, cog, sog])
    return out


def bench(size: int, n_vessels: int, steps: int, seed: int = 1) -> tuple[float, float, int]:
    grid = chart(size, seed)
    planner = make_planner("lsda-apf", grid, PlannerConfig())
    start = grid.cell2world(1, 1)
    goal = tuple(float(v) for v in grid.cell2world(size - 2, size - 2))
    state = KinematicState(float(start[0]), float(start[1]), 45.0, SPEED_MPS)
    ships = traffic(size, n_vessels, seed)
    planner.plan(OwnShip(state.east_m, state.north_m, 45.0, SPEED_MPS), goal, SPEED_MPS, [])  # build the caches
    planner.reset()
    times = []
    for k in range(steps):
        targets = [Target(f"T{i}", s[0], s[1], s[2], s[3]) for i, s in enumerate(ships)]
        own = OwnShip(state.east_m, state.north_m, state.heading_deg, state.speed_mps, float(k))
        t0 = time.perf_counter()
        move = planner.plan(own, goal, SPEED_MPS, targets)
        times.append(time.perf_counter() - t0)
        if move.mode == "arrived":
            break
        state = step(state, move.heading_deg, move.speed_mps, 1.0, planner.config.limits)
        for s in ships:
            s[0] += s[3] * math.sin(math.radians(s[2]))
            s[1] += s[3] * math.cos(math.radians(s[2]))
    t = np.array(times) * 1e6
    return float(np.median(t)), float(np.percentile(t, 90)), len(times)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="LSDA-APF planner step time vs grid size and vessel count")
    ap.add_argument("--steps", type=int, default=300, help="steps of the passage timed per case (default 300)")
    ap.add_argument("--sizes", type=int, nargs="+", default=[20, 50, 100, 200, 400], help="grid sizes (cells per side)")
    ap.add_argument("--vessels", type=int, nargs="+", default=[1, 5, 20, 50], help="other-vessel counts")
    args = ap.parse_args(argv)
    print(f"LSDA-APF plan() step time in microseconds, median / p90 over the passage (<= {args.steps} steps)")
    print(f"{'grid':>9} " + " ".join(f"{f'{n} vessels':>16}" for n in args.vessels))
    for size in args.sizes:
        cells = []
        for n in args.vessels:
            med, p90, _ = bench(size, n, args.steps)
            cells.append(f"{med:7.0f} / {p90:6.0f}")
        print(f"{size:>4}x{size:<4} " + " ".join(f"{c:>16}" for c in cells))
    med, p90, count = bench(200, 20, args.steps)
    verdict = "meets" if med <= 100 else "misses"
    print(f"target: median <= 100 us at 200x200 with 20 vessels -> {med:.0f} us over {count} steps "
          f"({verdict} the target)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
