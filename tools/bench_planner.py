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

    python tools/bench_planner.py [--markdown docs/bench/planner.md]   # issue 11's acceptance figures (below)
    python tools/bench_planner.py --table [--steps 300] [--sizes 20 50 100 200 400] [--vessels 1 5 20 50]

The acceptance figures, all in one run (medians and 90th percentiles of ``plan()``):

* global mode on a 200 x 200 chart of 5 m cells with 1200 rocks, with 0, 20 and 200
  targets far enough off that none opens an encounter (every step still screens them);
* 20 open encounters: 20 ships converging on the own ship in open water, and the part of that
  step that is the closed-form prediction (``kernels.candidates_approach``: every candidate's
  chords against every target, solved exactly); the rest is the decision layer;
* the best vectorised whole-map recompute in the same run: the static potential built once,
  each step only every target's own window of repulsion added, then the lowest of the 8
  neighbours;
* the floor: an 8-neighbour lookup in a precomputed potential;
* the global-mode step with 20 targets at 200 to 2000 cells a side (flat in chart size?), the
  least of three medians each.

Targets (issue 11): global mode <= 50 us at 20 targets and >= 5x faster than the
whole-map recompute; <= 200 us with 20 open encounters; flat from 200 to 2000.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np
from benchtable import Table

from usv_guidance.grid import OccupancyGrid
from usv_guidance.kinematics import KinematicState, step
from usv_guidance.messages import OwnShip
from usv_guidance.traffic import Traffic
from usv_guidance.encounters import EncounterParams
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


def sail(ships: list[list[float]], dt_s: float = 1.0) -> None:
    """Move each [east, north, cog, sog] ship straight on for ``dt_s``."""
    for x in ships:
        x[0] += x[3] * dt_s * math.sin(math.radians(x[2]))
        x[1] += x[3] * dt_s * math.cos(math.radians(x[2]))


def timed_plan(planner, state: KinematicState, t_s: float, goal, ships) -> tuple:
    """One ``plan()`` from ``state`` against the [east, north, cog, sog] ``ships``: (move, seconds).
    The ships come as a ``Traffic`` (arrays), as the daemon's tracker and the simulator give them."""
    targets = Traffic([f"T{i}" for i in range(len(ships))], [x[0] for x in ships], [x[1] for x in ships],
                      [x[2] for x in ships], [x[3] for x in ships])
    own = OwnShip(state.east_m, state.north_m, state.heading_deg, state.speed_mps, t_s)
    t0 = time.perf_counter()
    move = planner.plan(own, goal, SPEED_MPS, targets)
    return move, time.perf_counter() - t0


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
        move, took = timed_plan(planner, state, float(k), goal, ships)
        times.append(took)
        if move.mode == "arrived":
            break
        state = step(state, move.heading_deg, move.speed_mps, 1.0, planner.config.limits)
        sail(ships)
    t = np.array(times) * 1e6
    return float(np.median(t)), float(np.percentile(t, 90)), len(times)


def rock_chart(size: int, rocks: int, seed: int) -> OccupancyGrid:
    """``rocks`` round rocks of 0.5-2 cells' radius, none within 4 cells of the corners."""
    rng = np.random.default_rng(seed)
    grid = OccupancyGrid(size, size, cell_size_m=CELL_M)
    span = size * CELL_M
    for _ in range(rocks):
        grid.mark_circle(rng.uniform(0, span, 2), float(rng.uniform(0.5, 2.0)) * CELL_M)
    occ = grid.occupied.copy()
    occ[:4, :4] = False
    occ[-4:, -4:] = False
    return OccupancyGrid.from_array(occ, CELL_M)


def _percentiles(times_s) -> tuple[float, float]:
    t = np.asarray(times_s) * 1e6
    return float(np.median(t)), float(np.percentile(t, 90))


def global_mode_us(size: int, n_targets: int, steps: int, rocks: int | None = None, seed: int = 3):
    """The own ship sails the diagonal of a rocky chart; the targets sail away from it far
    off the chart's north-west corner (screened every step, never in an encounter)."""
    grid = rock_chart(size, rocks if rocks is not None else int(1200 * (size / 200) ** 2), seed)
    planner = make_planner("lsda-apf", grid, PlannerConfig())
    start = grid.cell2world(1, 1)
    goal = tuple(float(v) for v in grid.cell2world(size - 2, size - 2))
    planner.prepare([goal])
    rng = np.random.default_rng(seed)
    far = 3000.0 + size * CELL_M
    ships = [[-far + rng.uniform(-500, 500), far + rng.uniform(-500, 500), 315.0, rng.uniform(1, 4)] for _ in range(n_targets)]
    state = KinematicState(float(start[0]), float(start[1]), 45.0, SPEED_MPS)
    planner.plan(OwnShip(state.east_m, state.north_m, 45.0, SPEED_MPS), goal, SPEED_MPS, [])
    times, modes = [], []
    for k in range(steps):
        move, took = timed_plan(planner, state, float(k), goal, ships)
        times.append(took)
        modes.append(move.mode)
        if move.mode == "arrived":
            break
        state = step(state, move.heading_deg, move.speed_mps, 1.0, planner.config.limits)
        sail(ships)
    local = sum(1 for m in modes if m == "local")
    return (*_percentiles(times), len(times), local)


def encounters_us(n_targets: int, steps: int, seed: int = 5, kernel_us: list | None = None,
                  solves: list | None = None):
    """20 ships converging on the own ship in open water, each on a collision course that
    meets her within the encounter horizon: steps timed while all of them are open. The own
    ship holds her course and speed whatever the planner says (the meetings stay open: it is
    the cost of a step with 20 of them that is measured, not how she resolves them).

    With ``kernel_us`` (a list), each step with all of them open also appends the closed-form
    prediction's own time in it (``kernels.candidates_approach``, one compiled call: the share of
    the step that is the geometry, the rest is the decision layer's Python) and with
    ``solves`` the number of segment-target pairs it solved exactly."""
    size = 400
    grid = OccupancyGrid(size, size, cell_size_m=CELL_M)
    # a 100 m safe distance (a harbour USV's): meetings that open a minute or two ahead
    planner = make_planner("lsda-apf", grid, PlannerConfig(encounters=EncounterParams(safe_distance_m=100.0)))
    timing = planner.timing(SPEED_MPS)
    centre = size * CELL_M / 2
    goal = (centre, centre + 950.0)
    planner.prepare([goal])
    rng = np.random.default_rng(seed)
    ships = []
    for i in range(n_targets):
        t_meet = rng.uniform(0.7, 1.0) * timing.horizon_s
        meet = (centre, centre - 300.0 + SPEED_MPS * t_meet)
        cog = float(rng.uniform(0, 360))
        sog = float(rng.uniform(1.0, 4.0))
        ships.append([meet[0] - sog * t_meet * math.sin(math.radians(cog)), meet[1] - sog * t_meet * math.cos(math.radians(cog)), cog, sog])
    state = KinematicState(centre, centre - 300.0, 0.0, SPEED_MPS)
    times, opened = [], []
    took: list[tuple[float, int]] = []
    if kernel_us is not None:
        from usv_guidance import kernels
        from usv_guidance.behaviours import prediction

        real = prediction.candidates_approach

        def timed(own, heads, speeds, cap, hull, horizon_s, targets, m):
            t0 = time.perf_counter()
            out = real(own, heads, speeds, cap, hull, horizon_s, targets, m)
            spent = time.perf_counter() - t0
            count = kernels.candidate_segments(own, heads, speeds, cap, hull, horizon_s)[5]
            took.append((spent, int(count.sum()) * len(targets[0])))
            return out

        prediction.candidates_approach = timed
    try:
        for k in range(steps):
            move, dt = timed_plan(planner, state, float(k), goal, ships)
            if len(planner.book.open) >= n_targets:
                times.append(dt)
                if kernel_us is not None and took:
                    kernel_us.append(took[-1][0] * 1e6)
                    if solves is not None:
                        solves.append(took[-1][1])
            took.clear()
            opened.append(len(planner.book.open))
            state = step(state, 0.0, SPEED_MPS, 1.0, planner.config.limits)
            sail(ships)
    finally:
        if kernel_us is not None:
            prediction.candidates_approach = real
    if not times:
        return math.nan, math.nan, 0, max(opened)
    return (*_percentiles(times), len(times), max(opened))


def prediction_share(n_targets: int, steps: int) -> tuple[float, float]:
    """The closed-form prediction's part of the step with ``n_targets`` open encounters: (segment-
    target pairs solved exactly a step, the kernel's median time in us), over the steps with all
    of them open (a second, untimed-step run: the timer around the kernel costs the step a little)."""
    kernel_us: list[float] = []
    solves: list[int] = []
    encounters_us(n_targets, steps, kernel_us=kernel_us, solves=solves)
    if not kernel_us:
        return math.nan, math.nan
    return float(np.median(solves)), float(np.median(kernel_us))


def whole_map_recompute_us(size: int, n_targets: int, steps: int, seed: int = 3):
    """The best vectorised recompute: the static potential of the chart built once; each step a
    copy of it, each target's repulsion added in its own window only, the 8 neighbours read."""
    from usv_guidance.fields import attractive_potential, goal_weighted_repulsive_potential

    grid = rock_chart(size, int(1200 * (size / 200) ** 2), seed)
    p = PlannerConfig().fields
    ix, iy = np.meshgrid(np.arange(size) + 0.5, np.arange(size) + 0.5, indexing="ij")
    goal = (size - 1.5, size - 1.5)
    rho_goal = np.hypot(ix - goal[0], iy - goal[1])
    rho_obs = grid.obstacle_distance_cells(ix.ravel(), iy.ravel()).reshape(size, size)
    static = attractive_potential(rho_goal, p.xi) + goal_weighted_repulsive_potential(rho_obs, rho_goal, p.rho0_cells, p.eta)
    rng = np.random.default_rng(seed)
    r = int(math.ceil(p.rho0_cells)) + 1
    offs = np.arange(-r, r + 1)
    times = []
    for _ in range(steps):
        cells = rng.integers(r, size - r, (n_targets, 2))
        own = rng.integers(1, size - 1, 2)
        t0 = time.perf_counter()
        u = static.copy()
        for cx, cy in cells:
            wx, wy = cx + offs[:, None], cy + offs[None, :]
            d = np.hypot(wx - cx, wy - cy)
            u[cx - r:cx + r + 1, cy - r:cy + r + 1] += goal_weighted_repulsive_potential(np.maximum(d, 0.5), rho_goal[cx - r:cx + r + 1, cy - r:cy + r + 1], p.rho0_cells, p.eta)
        block = u[own[0] - 1:own[0] + 2, own[1] - 1:own[1] + 2]
        np.unravel_index(int(np.argmin(block)), block.shape)
        times.append(time.perf_counter() - t0)
    return _percentiles(times)


def lookup_floor_us(steps: int, size: int = 200, seed: int = 3):
    """An 8-neighbour lookup in a precomputed potential: what a step cannot go under in numpy."""
    rng = np.random.default_rng(seed)
    u = rng.random((size, size))
    times = []
    for _ in range(steps):
        own = rng.integers(1, size - 1, 2)
        t0 = time.perf_counter()
        block = u[own[0] - 1:own[0] + 2, own[1] - 1:own[1] + 2]
        np.unravel_index(int(np.argmin(block)), block.shape)
        times.append(time.perf_counter() - t0)
    return _percentiles(times)


def acceptance(steps: int, markdown: Path | None = None) -> None:
    table = Table("Planner step (tools/bench_planner.py)")
    print(f"planner step, microseconds, median / p90 (<= {steps} steps each)")
    g = {}
    for n in (0, 20, 200):
        med, p90, count, local = global_mode_us(200, n, steps)
        g[n] = med
        print(f"  global mode, 200x200, 1200 rocks, {n:>3} targets: {med:7.0f} / {p90:7.0f}  ({count} steps, {local} not global)")
        table.row(f"global mode, 200 x 200 cells, 1200 rocks, {n} targets: median (p90)", f"{med:.0f} ({p90:.0f})", "us",
                  target="<= 50 us" if n == 20 else "", ok=med <= 50 if n == 20 else None)
    med, p90, count, most = encounters_us(20, steps)
    print(f"  20 open encounters (open water):             {med:7.0f} / {p90:7.0f}  ({count} steps with {most} open)")
    table.row("20 open encounters, open water: median (p90)", f"{med:.0f} ({p90:.0f})", "us", target="<= 200 us",
              ok=med <= 200)
    pairs, kernel = prediction_share(20, steps)
    print(f"    of which the closed-form prediction: {kernel:.0f} us ({pairs:.0f} segment-target pairs solved exactly); "
          f"the rest is the decision layer")
    table.row(f"of which the closed-form prediction ({pairs:.0f} segment-target pairs a step)", f"{kernel:.0f}", "us")
    wm, wm90 = whole_map_recompute_us(200, 20, steps)
    print(f"  whole-map recompute, 200x200, 20 targets:     {wm:7.0f} / {wm90:7.0f}")
    table.row("whole-map recompute, 200 x 200, 20 targets: median (p90)", f"{wm:.0f} ({wm90:.0f})", "us")
    table.row("global mode's speed-up over the recompute", f"{wm / g[20]:.1f}x", "", target=">= 5x", ok=wm / g[20] >= 5)
    fl, fl90 = lookup_floor_us(steps)
    print(f"  8-neighbour lookup floor:                    {fl:7.1f} / {fl90:7.1f}")
    table.row("8-neighbour lookup floor: median (p90)", f"{fl:.1f} ({fl90:.1f})", "us")
    # flat or not is a comparison of sizes, and this VM's speed swings within a minute: each
    # size is the least of three runs' medians, the sizes interleaved
    runs: dict[int, list[float]] = {size: [] for size in (200, 500, 1000, 2000)}
    for _ in range(3):
        for size in runs:
            runs[size].append(global_mode_us(size, 20, min(steps, 150))[0])
    flat = {size: min(v) for size, v in runs.items()}
    print("  global mode, 20 targets, by chart size (least of 3 medians): "
          + ", ".join(f"{k}x{k} {v:.0f}" for k, v in flat.items()))
    for k, v in flat.items():
        table.row(f"global mode, 20 targets, {k} x {k} cells (least of 3 medians)", v, "us")
    table.row("2000 x 2000 over 200 x 200", f"{flat[2000] / flat[200]:.2f}", "", target="<= 1.2",
              ok=flat[2000] / flat[200] <= 1.2)

    def verdict(ok: bool) -> str:
        return "meets" if ok else "misses"
    print(f"targets: global <= 50 us at 20 targets -> {g[20]:.0f} us ({verdict(g[20] <= 50)}); "
          f">= 5x faster than the whole-map recompute -> {wm / g[20]:.1f}x ({verdict(wm / g[20] >= 5)}); "
          f"<= 200 us with 20 open encounters -> {med:.0f} us ({verdict(med <= 200)}); "
          f"2000x2000 / 200x200 -> {flat[2000] / flat[200]:.2f} ({verdict(flat[2000] / flat[200] <= 1.2)} flat within 20 %)")
    table.write(markdown)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="LSDA-APF planner step time: issue 11's acceptance figures, or "
                                             "(--table) step time vs grid size and vessel count")
    ap.add_argument("--steps", type=int, default=300, help="steps of the passage timed per case (default 300)")
    ap.add_argument("--sizes", type=int, nargs="+", default=[20, 50, 100, 200, 400], help="grid sizes (cells per side)")
    ap.add_argument("--vessels", type=int, nargs="+", default=[1, 5, 20, 50], help="other-vessel counts")
    ap.add_argument("--table", action="store_true", help="the grid size x vessel count table instead")
    ap.add_argument("--markdown", type=Path, metavar="FILE",
                    help="also write the acceptance figures as a Markdown table with the machine (docs/bench/planner.md)")
    args = ap.parse_args(argv)
    if not args.table:
        acceptance(args.steps, args.markdown)
        return 0
    print(f"LSDA-APF plan() step time in microseconds, median / p90 over the passage (<= {args.steps} steps)")
    print(f"{'grid':>9} " + " ".join(f"{f'{n} vessels':>16}" for n in args.vessels))
    for size in args.sizes:
        cells = []
        for n in args.vessels:
            med, p90, _ = bench(size, n, args.steps)
            cells.append(f"{med:7.0f} / {p90:6.0f}")
        print(f"{size:>4}x{size:<4} " + " ".join(f"{c:>16}" for c in cells))
    med, p90, count = bench(200, 20, args.steps)
    print(f"200x200 with 20 vessels: median {med:.0f} us over {count} steps "
          f"(issue 11's targets are judged by the run without --table)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
