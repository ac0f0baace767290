#!/usr/bin/env python3
"""Benchmarks of the evaluation side, each printing a table:

1. planner step time vs grid size and vessel count, LSDA-APF (potentials only at the
   34 candidate points, distance transform built once per chart) against the
   textbook approach that recomputes the potential over the whole map every step
   (a distance transform of the map with the vessels rasterised in, attraction and
   repulsion for every cell, then the lowest neighbour), and their ratio;
2. simulated steps per second of the in-process simulator (Imazu case 13);
3. wall time of the 22 Imazu cases with 1 and 2 worker processes.

    python tools/bench_eval.py [--steps 100]

Targets: the planner step >= 100x faster than the whole-map recompute at 200 x 200;
22 Imazu cases in under 2 s of wall time on this machine.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from scipy import ndimage

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_planner import bench as lsda_step_us  # noqa: E402
from bench_planner import chart  # noqa: E402

from usv_guidance.eval.imazu import imazu_scenarios  # noqa: E402
from usv_guidance.eval.runner import run_suite  # noqa: E402
from usv_guidance.fields import FieldParams, attractive_potential, goal_weighted_repulsive_potential  # noqa: E402
from usv_guidance.scenario import parse_scenario  # noqa: E402
from usv_guidance.sim.world import simulate  # noqa: E402


def whole_map_step_us(size: int, n_vessels: int, steps: int, seed: int = 1) -> float:
    """The textbook step: the whole potential matrix anew, then descend one cell."""
    grid = chart(size, seed)
    p = FieldParams()
    rng = np.random.default_rng(seed)
    ix, iy = np.meshgrid(np.arange(size), np.arange(size), indexing="ij")
    goal = (size - 2, size - 2)
    times = []
    for k in range(steps):
        vessels = rng.integers(0, size, (n_vessels, 2))
        t0 = time.perf_counter()
        occ = grid.occupied.copy()
        occ[vessels[:, 0], vessels[:, 1]] = True            # moving vessels: the map changes every step
        rho_obs = ndimage.distance_transform_edt(~occ)
        rho_goal = np.hypot(ix - goal[0], iy - goal[1])
        u = attractive_potential(rho_goal, p.xi) + goal_weighted_repulsive_potential(rho_obs, rho_goal, p.rho0_cells,
                                                                                      p.eta)
        c = (size // 2, size // 2)
        block = u[c[0] - 1:c[0] + 2, c[1] - 1:c[1] + 2]
        np.unravel_index(int(np.argmin(block)), block.shape)
        times.append(time.perf_counter() - t0)
    return float(np.median(times) * 1e6)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="evaluation benchmarks")
    ap.add_argument("--steps", type=int, default=100)
    args = ap.parse_args(argv)

    print("1. planner step, median microseconds: LSDA-APF / whole-map recompute (ratio)")
    sizes, counts = [50, 100, 200, 400], [1, 20, 50]
    print(f"{'grid':>9} " + " ".join(f"{f'{n} vessels':>24}" for n in counts))
    ratio_200 = None
    for size in sizes:
        cells = []
        for n in counts:
            lsda, _, _ = lsda_step_us(size, n, args.steps)
            whole = whole_map_step_us(size, n, max(10, args.steps // 5))
            cells.append(f"{lsda:6.0f} / {whole:8.0f} ({whole / lsda:5.1f}x)")
            if size == 200 and n == 20:
                ratio_200 = whole / lsda
        print(f"{size:>4}x{size:<4} " + " ".join(f"{c:>24}" for c in cells))
    print(f"   target: >= 100x at 200x200 -> {ratio_200:.1f}x ({'meets' if ratio_200 >= 100 else 'misses'})")

    spec = imazu_scenarios()[12]
    scn = parse_scenario(spec)
    t0 = time.perf_counter()
    r = simulate(scn)
    wall = time.perf_counter() - t0
    steps = int(r.t_end_s / scn.dt_s)
    print(f"2. simulator: {steps} steps of {scn.name} ({len(scn.vessels)} vessels) in {wall:.2f} s = "
          f"{steps / wall:.0f} steps/s")

    specs = imazu_scenarios()
    print("3. the 22 Imazu cases, wall time")
    for workers in (1, 2):
        t0 = time.perf_counter()
        run_suite(specs, workers=workers)
        wall = time.perf_counter() - t0
        verdict = "meets" if wall < 2.0 else "misses"
        print(f"   {workers} worker(s): {wall:.2f} s (target < 2 s: {verdict})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
