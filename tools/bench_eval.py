#!/usr/bin/env python3
"""Benchmarks of the evaluation side: issue 11's acceptance figures, printed as numbers.

1. simulated steps per second of the in-process simulator with 21 vessels (one guided boat
   crossing a 2 km square of open water diagonally while 20 straight ships cross her way:
   ``bench_planner.traffic``), and of Imazu case 13 (4 vessels);
2. wall time of the 22 Imazu cases (ship scale, no plots) with 1 and 2 worker processes;
3. wall time of ``--random`` (1000) random encounters with obstacles (``--scale``, usv by
   default; seed 1) on 2 workers -- the suite ``usv-guidance evaluate random`` runs, then
   Imazu case 13's steps/s again: on a shared VM the machine's speed drifts during a long run,
   and the two figures show by how much.

    python tools/bench_eval.py [--random 1000] [--scale usv|ship|model] [--table] [--markdown docs/bench/eval.md]

``--table`` adds the old table: the planner step against the textbook whole-map recompute
at 50..400 cells a side and 1/20/50 vessels.

Targets (issue 11): >= 3000 simulated steps/s with 21 vessels; the 22 Imazu cases in < 2 s
on 2 workers; 1000 random encounters in < 60 s on 2 cores.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from scipy import ndimage

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_planner import CELL_M, SPEED_MPS, chart, traffic  # noqa: E402
from bench_planner import bench as lsda_step_us  # noqa: E402
from benchtable import Table  # noqa: E402

from usv_guidance.eval.imazu import imazu_scenarios  # noqa: E402
from usv_guidance.eval.random_suite import random_scenarios  # noqa: E402
from usv_guidance.eval.scales import SCALES  # noqa: E402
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


def sim21_scenario(size: int = 400, n_ships: int = 20, seed: int = 1) -> dict:
    """One guided boat from the south-west corner to the north-east one of ``size`` 5 m cells of
    open water, ``n_ships`` straight ships crossing her diagonal (``bench_planner.traffic``)."""
    span = size * CELL_M
    vessels = [{"name": "USV", "start_m": [2.5 * CELL_M, 2.5 * CELL_M],
                "goal_m": [span - 2.5 * CELL_M, span - 2.5 * CELL_M], "speed_mps": SPEED_MPS, "heading_deg": 45.0,
                "guidance": "lsda-apf"}]
    for i, (e, n, cog, sog) in enumerate(traffic(size, n_ships, seed)):
        vessels.append({"name": f"T{i + 1}", "start_m": [e, n], "heading_deg": cog, "speed_mps": sog,
                        "guidance": "straight"})
    return {"name": "sim21", "dt_s": 1.0, "max_time_s": 2.0 * span * 2 ** 0.5 / SPEED_MPS, "safe_distance_m": 50.0,
            "collision_distance_m": 5.0, "grid": {"cell_size_m": CELL_M, "width": size, "height": size},
            "vessel": vessels}


def steps_per_s(spec: dict) -> tuple[int, float, object]:
    scn = parse_scenario(spec, source=spec["name"])
    simulate(scn)                       # the kernels and the goal's field, once
    t0 = time.perf_counter()
    r = simulate(scn)
    wall = time.perf_counter() - t0
    return int(round(r.t_end_s / scn.dt_s)), wall, r


def planner_table(steps: int) -> None:
    print("planner step, median microseconds: LSDA-APF / whole-map recompute (ratio)")
    sizes, counts = [50, 100, 200, 400], [1, 20, 50]
    print(f"{'grid':>9} " + " ".join(f"{f'{n} vessels':>24}" for n in counts))
    for size in sizes:
        cells = []
        for n in counts:
            lsda, _, _ = lsda_step_us(size, n, steps)
            whole = whole_map_step_us(size, n, max(10, steps // 5))
            cells.append(f"{lsda:6.0f} / {whole:8.0f} ({whole / lsda:5.1f}x)")
        print(f"{size:>4}x{size:<4} " + " ".join(f"{c:>24}" for c in cells))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="evaluation benchmarks: issue 11's acceptance figures")
    ap.add_argument("--random", type=int, default=1000, metavar="N", help="random encounters to time (0: skip)")
    ap.add_argument("--scale", choices=sorted(SCALES), default="usv", help="scale of the random encounters")
    ap.add_argument("--table", action="store_true", help="also the planner vs whole-map recompute table")
    ap.add_argument("--steps", type=int, default=100, help="planner steps per case of --table")
    ap.add_argument("--markdown", type=Path, metavar="FILE",
                    help="also write the figures as a Markdown table with the machine (docs/bench/eval.md)")
    args = ap.parse_args(argv)
    table = Table("Simulator and suites (tools/bench_eval.py)")

    steps, wall, r = steps_per_s(sim21_scenario())
    own = r.vessels[0]
    verdict = "meets" if steps / wall >= 3000 else "misses"
    print(f"1. simulator, 1 guided + 20 straight ships: {steps} steps in {wall:.2f} s = {steps / wall:.0f} steps/s "
          f"(target >= 3000: {verdict}); she arrived: {own.arrived}, {len(own.encounters)} encounter events")
    table.row("simulator, 1 guided + 20 straight ships", steps / wall, "steps/s", target=">= 3000", ok=steps / wall >= 3000)
    steps, wall, r = steps_per_s(imazu_scenarios()[12])
    reference = steps / wall
    print(f"   simulator, imazu-13 (4 vessels): {steps} steps in {wall:.2f} s = {reference:.0f} steps/s")
    table.row("simulator, Imazu case 13 (4 vessels)", reference, "steps/s")

    specs = imazu_scenarios()
    print("2. the 22 Imazu cases (ship scale, no plots), wall time")
    for workers in (1, 2):
        t0 = time.perf_counter()
        run_suite(specs, workers=workers)
        wall = time.perf_counter() - t0
        verdict = "meets" if wall < 2.0 else "misses"
        print(f"   {workers} worker(s): {wall:.2f} s (target < 2 s on 2: {verdict})")
        table.row(f"the 22 Imazu cases, ship scale, {workers} worker(s)", f"{wall:.2f}", "s",
                  target="< 2 s" if workers == 2 else "", ok=wall < 2.0 if workers == 2 else None)

    if args.random:
        specs = random_scenarios(args.random, seed=1, obstacles=True, scale=SCALES[args.scale])
        t0 = time.perf_counter()
        rows = run_suite(specs, workers=2)
        wall = time.perf_counter() - t0
        verdict = "meets" if wall < 60.0 * args.random / 1000 else "misses"
        print(f"3. {args.random} random encounters ({args.scale} scale, obstacles, seed 1) on 2 workers: {wall:.1f} s, "
              f"{len(rows)} runs (target < 60 s per 1000: {verdict})")
        table.row(f"{args.random} random encounters ({args.scale} scale, obstacles, seed 1), 2 workers", wall, "s",
                  target=f"< {60.0 * args.random / 1000:.0f} s", ok=wall < 60.0 * args.random / 1000)
        # a shared VM's speed drifts over a minute-long run: the same yardstick again, to compare runs
        steps, wall, r = steps_per_s(imazu_scenarios()[12])
        print(f"   simulator, imazu-13 again after it: {steps / wall:.0f} steps/s (before it: {reference:.0f}; "
              f"the machine's speed over the run)")
        table.row("simulator, Imazu case 13 again after them (the machine's drift)", steps / wall, "steps/s")
    if args.table:
        planner_table(args.steps)
    table.write(args.markdown)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
