#!/usr/bin/env python3
"""Benchmark: a real S-57 cell, from files to the first setpoint, and the cost against the
size of the window rasterised.

In a fresh process (so that memory is this run's alone), as the daemon does with
``--chart CELL.000 --draft-m D`` and a mission downloaded from the autopilot:

* ``read``: the cell and its updates (pyogrio) and the rules for her draft (``charts.rules``);
* ``store``: the features projected into the mission's frame, in an STRtree;
* ``window``: the mission's grid (the box round a route plus 300 m) rasterised from the
  features at the cell size, inflated by the chart margin (``mission.chart.chart_around``);
* ``planner``: the planner made and prepared for the route (the escape's distance field);
* ``first plan``: the first step (with the distance transform of the rocks);
* ``ready``: the sum; ``peak MB``: the process's high-water resident memory.

Then, in the same process, the window rasterised alone for squares of growing side (the
vectors stay the same; only the window grows), and the planner's step time (median of 30)
on each: the step must not grow with the window.

    python tools/bench_chart.py [--cell ../shared/testdata/charts/US4MD81M/US4MD81M.000] [--cell-m 10]

Target (issue 27): the whole NOAA cell at 10 m, ready for a 20 km route in under 2 s and
under 500 MB.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

DEFAULT_CELL = Path(__file__).resolve().parent.parent.parent / "shared/testdata/charts/US4MD81M/US4MD81M.000"
# a 20 km route down the Chesapeake's main channel, off Annapolis to off Herring Bay (charted 10-30 m)
ROUTE_DEG = [(38.9500, -76.4000), (38.8600, -76.4000), (38.7700, -76.4500)]


def _peak_mb() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return float(line.split()[1]) / 1024.0
    return float("nan")


def child(cell: str, cell_m: float) -> dict:
    from usv_guidance.warm import warm
    from usv_guidance.charts import ChartVessel, raster, read_chart
    from usv_guidance.charts.store import ChartStore
    from usv_guidance.geo import LocalFrame
    from usv_guidance.mission.chart import chart_around
    from usv_guidance.planners import PlannerConfig, make_planner
    from usv_guidance.messages import OwnShip

    warm()
    raster.warm()
    base_mb = _peak_mb()
    t0 = time.perf_counter()
    features = read_chart([cell], ChartVessel(2.0, 0.5))
    t1 = time.perf_counter()
    frame = LocalFrame(*ROUTE_DEG[0])
    store = ChartStore(features, frame)
    t2 = time.perf_counter()
    route_m = [frame.geodetic2enu(lat, lon) for lat, lon in ROUTE_DEG[1:]]
    chart = chart_around(frame, route_m, (0.0, 0.0), border_m=300.0, cell_size_m=cell_m, enc=features,
                         chart_margin_m=25.0)
    t3 = time.perf_counter()
    planner = make_planner("lsda-apf", chart.grid, PlannerConfig())
    planner.prepare(route_m)
    t4 = time.perf_counter()
    own = OwnShip(0.0, 0.0, 180.0, 2.0, 0.0)
    planner.plan(own, route_m[0], 2.0, [])
    t5 = time.perf_counter()
    length_m = sum(((b[0] - a[0]) ** 2 + (b[1] - a[1]) ** 2) ** 0.5 for a, b in zip([(0.0, 0.0)] + route_m, route_m))
    out = {"read_s": t1 - t0, "store_s": t2 - t1, "window_s": t3 - t2, "planner_s": t4 - t3, "first_plan_s": t5 - t4,
           "ready_s": t5 - t0, "peak_mb": _peak_mb(), "imports_mb": base_mb, "route_km": length_m / 1000.0,
           "grid": [chart.grid.width, chart.grid.height], "features": len(features)}
    sizes = []
    for side_km in (2, 5, 10, 20):
        n = int(side_km * 1000 / cell_m)
        t = time.perf_counter()
        occ = store.rasterise(n, n, cell_m, (-n * cell_m / 2, -n * cell_m / 2 - 10000.0))
        r = time.perf_counter() - t
        from usv_guidance.grid import OccupancyGrid

        p = make_planner("lsda-apf", OccupancyGrid.from_array(occ, cell_m, (-n * cell_m / 2, -n * cell_m / 2 - 10000.0)),
                         PlannerConfig())
        goal = (0.0, -12000.0)
        p.prepare([goal])
        p.plan(own, goal, 2.0, [])
        steps = []
        for k in range(30):
            s = time.perf_counter()
            p.plan(OwnShip(0.0, -10000.0 - k, 180.0, 2.0, float(k)), goal, 2.0, [])
            steps.append(time.perf_counter() - s)
        sizes.append({"side_km": side_km, "cells": n * n, "rasterise_s": r, "step_us": statistics.median(steps) * 1e6})
    out["sizes"] = sizes
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cell", default=str(DEFAULT_CELL), help="an S-57 base cell (.000)")
    ap.add_argument("--cell-m", type=float, default=10.0, help="grid cell size, metres (default 10)")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(child(args.cell, args.cell_m)))
        return 0
    run = subprocess.run([sys.executable, __file__, "--child", "--cell", args.cell, "--cell-m", str(args.cell_m)],
                         capture_output=True, text=True)
    if run.returncode:
        print(run.stderr.strip().splitlines()[-1] if run.stderr.strip() else "the child failed", file=sys.stderr)
        return run.returncode
    r = json.loads(run.stdout.strip().splitlines()[-1])
    print(f"{Path(args.cell).name}: {r['features']} features; a {r['route_km']:.1f} km route, grid "
          f"{r['grid'][0]} x {r['grid'][1]} cells of {args.cell_m:g} m")
    print(f"  read {r['read_s']:.2f} s  store {r['store_s']:.2f} s  window {r['window_s']:.2f} s  "
          f"planner {r['planner_s']:.2f} s  first plan {r['first_plan_s']:.2f} s")
    print(f"  ready {r['ready_s']:.2f} s, peak {r['peak_mb']:.0f} MB ({r['imports_mb']:.0f} MB after imports "
          "and the kernels' load)")
    print("  window side   cells        rasterise   planner step (median of 30)")
    for s in r["sizes"]:
        print(f"  {s['side_km']:>5} km  {s['cells']:>11,}  {s['rasterise_s']:>8.2f} s  {s['step_us']:>10.0f} us")
    return 0


if __name__ == "__main__":
    sys.exit(main())
