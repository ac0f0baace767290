"""Run a suite: every scenario in its own simulation, in parallel processes on this
machine (``workers``) or on a Dask distributed cluster (``scheduler``).

A run is a pure function of its scenario (``run_one``): the simulator is
deterministic and seeds live in the scenario, so a suite gives the same results
whichever way it is spread, result for result.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from usv_guidance.warm import warm
from usv_guidance.eval.judge import judge_run
from usv_guidance.scenario import parse_scenario
from usv_guidance.sim.metrics import reversals
from usv_guidance.sim.world import simulate
from usv_guidance.timing import manoeuvre_time_s


def run_one(spec: dict, planner: str | None = None, plot_dir: str | None = None) -> dict:
    """Simulate one scenario dict; the metrics of its guided (own) ships, no tracks."""
    scn = parse_scenario(spec, source=spec.get("name", "<scenario>"))
    result = simulate(scn, planner=planner)
    data = result.to_json()
    judged = judge_run(data, scn)
    rows = []
    idx = {v.spec.name: i for i, v in enumerate(result.vessels)}
    for v in data["vessels"]:
        if v["guidance"] == "straight":
            continue
        i = idx[v["name"]]
        t_cpa = {}
        min_sep, t_min = math.inf, None
        for (a, b), (sep, t, _, _) in result.closest.items():
            if i in (a, b):
                other = result.vessels[b if a == i else a].spec.name
                t_cpa[other] = t
                if sep < min_sep:
                    min_sep, t_min = sep, t
        start = result.vessels[i].spec.start_m
        goal = result.vessels[i].spec.goal_m
        straight = math.hypot(goal[0] - start[0], goal[1] - start[1]) if goal else float("nan")
        verdicts = [x.to_dict() for x in judged[v["name"]]]
        astar = None
        if scn.grid.chart is not None and goal is not None:     # in a chart: her path against A*'s on her grid
            from usv_guidance.sim.reference import astar_reference

            spec_v = result.vessels[i].spec
            # the grid her planner sailed on (the chart's rasters are kept per process)
            ref = astar_reference(scn.grid.build(), start, goal) if not spec_v.waypoints_m else None
            astar = ref["path_length_m"] if ref else None
        rows.append({
            "scenario": scn.name, "description": scn.description, "vessel": v["name"], "planner": v["guidance"],
            "targets": len(result.vessels) - 1, "collided": v["collided"] or v["grounded"],
            "grounded": v["grounded"],
            "near_miss": min_sep < scn.safe_distance_m, "min_separation_m": None if math.isinf(min_sep) else min_sep,
            "t_min_separation_s": t_min, "reached_goal": v["reached_goal"], "time_s": v["time_s"],
            "path_length_m": v["path_length_m"], "straight_length_m": straight,
            "path_efficiency": (v["path_length_m"] / straight) if straight and straight > 0 else None,
            "astar_length_m": astar,
            "inflection_points": v["inflection_points"], "cost": v["cost"]["total"],
            "safe_distance_m": scn.safe_distance_m, "encounters": verdicts,
            "compliant": sum(1 for e in verdicts if e["compliant"]), "encounter_count": len(verdicts),
            "reopenings": sum(1 for e in v["encounters"] if e["event"] == "reopen"),
            "planner_encounters": sum(1 for e in v["encounters"] if e["event"] == "start"),
            "reversals": reversals(result.vessels[i].track, manoeuvre_time_s(
                scn.safe_distance_m, result.vessels[i].spec.speed_mps, result.vessels[i].spec.max_turn_rate_deg_s)),
            "flip_flops": result.vessels[i].flip_flops,
        })
    if plot_dir:
        from usv_guidance.sim.plot import plot_result

        plot_result(result, Path(plot_dir) / f"{scn.name}.png")
    return {"scenario": scn.name, "rows": rows}


def run_suite(specs: list[dict], *, planner: str | None = None, workers: int = 1, scheduler: str | None = None,
              plot_dir: str | None = None, progress=None) -> list[dict]:
    """Results in the order of ``specs``; ``progress(done, total)`` is called as runs finish."""
    total = len(specs)
    results: list = [None] * total
    tick = progress or (lambda done, total: None)
    if scheduler:
        from dask.distributed import Client, as_completed as dask_completed

        with Client(scheduler) as client:
            futures = [client.submit(run_one, s, planner, plot_dir, key=f"run-{k}-{s.get('name', k)}", pure=False)
                       for k, s in enumerate(specs)]
            index = {f.key: k for k, f in enumerate(futures)}
            for done, fut in enumerate(dask_completed(futures), start=1):
                results[index[fut.key]] = fut.result()
                tick(done, total)
        return results
    if workers <= 1:
        for k, s in enumerate(specs):
            results[k] = run_one(s, planner, plot_dir)
            tick(k + 1, total)
        return results
    # the compiled kernels once, here: forked workers inherit them instead of each importing
    # numba and loading every kernel from its cache (about half a second a worker)
    warm()
    with ProcessPoolExecutor(max_workers=min(workers, os.cpu_count() or workers)) as pool:
        futures = {pool.submit(run_one, s, planner, plot_dir): k for k, s in enumerate(specs)}
        for done, fut in enumerate(as_completed(futures), start=1):
            results[futures[fut]] = fut.result()
            tick(done, total)
    return results
