"""Reports of a suite: the table on the terminal, results.csv, results.json, summary plots."""

from __future__ import annotations

import csv
import json
import math
from collections import defaultdict
from pathlib import Path

import numpy as np

from usv_guidance.sim.metrics import FLIP_FLOP_AWAY_DEG, FLIP_FLOP_BACK_DEG

CSV_FIELDS = ["scenario", "vessel", "planner", "targets", "collided", "grounded", "near_miss", "min_separation_m",
              "t_min_separation_s", "reached_goal", "time_s", "path_length_m", "straight_length_m", "path_efficiency",
              "astar_length_m",
              "inflection_points", "cost", "encounter_count", "compliant", "reopenings", "reversals", "flip_flops", "description"]


def rows_of(results: list[dict]) -> list[dict]:
    return [row for r in results for row in r["rows"]]


def summary(rows: list[dict]) -> dict:
    n = len(rows)
    enc = [e for r in rows for e in r["encounters"]]
    by_type: dict = defaultdict(lambda: {"encounters": 0, "compliant": 0, "runs_ok": 0, "runs": 0})
    for r in rows:
        kinds = {e["type"] for e in r["encounters"]} or {"none"}
        ok = r["reached_goal"] and not r["collided"]
        for k in kinds:
            by_type[k]["runs"] += 1
            by_type[k]["runs_ok"] += int(ok)
    for e in enc:
        by_type[e["type"]]["encounters"] += 1
        by_type[e["type"]]["compliant"] += int(e["compliant"])
    seps = [r["min_separation_m"] for r in rows if r["min_separation_m"] is not None]
    from usv_guidance.eval.judge import RULES

    by_rule = {rule: {"judged": sum(rule in e.get("rules", {}) for e in enc),
                      "passed": sum(bool(e.get("rules", {}).get(rule)) for e in enc)} for rule in RULES}
    return {
        "runs": n, "collisions": sum(r["collided"] for r in rows), "groundings": sum(bool(r.get("grounded")) for r in rows), "collision_rate": (sum(r["collided"] for r in rows) / n) if n else 0.0,
        "near_misses": sum(r["near_miss"] for r in rows), "reached_goal": sum(r["reached_goal"] for r in rows),
        "encounters": len(enc), "compliant": sum(e["compliant"] for e in enc),
        "min_separation_m": min(seps) if seps else None, "by_type": dict(by_type), "by_rule": by_rule,
        "close_quarters": sum(bool(e.get("close_quarters")) for e in enc),
        "reopenings": sum(r.get("reopenings", 0) for r in rows),
        "not_arrived": [r["scenario"] + ":" + r["vessel"] for r in rows if not r["reached_goal"]],
        "reversals": sum(r.get("reversals", 0) for r in rows),
        "flip_flops": sum(r.get("flip_flops", 0) for r in rows),
        "runs_flip_flopping": sum(1 for r in rows if r.get("flip_flops", 0)),
        # the margin kept: the 5th percentile of (least separation / m) over the runs
        "separation_p5_over_m": (float(np.percentile([r["min_separation_m"] / r["safe_distance_m"] for r in rows
                                                      if r["min_separation_m"] is not None], 5))
                                 if seps else None),
    }


def table(rows: list[dict], s: dict) -> str:
    charted = any(r.get("astar_length_m") is not None for r in rows)   # a suite in a chart: her path against A*'s
    width = max([22] + [len(r["scenario"]) for r in rows])
    head = f"{'scenario':<{width}} {'tgt':>3} {'result':<10} {'min sep m':>9} {'eff':>5} {'time s':>7} {'COLREGS':>8}"
    lines = [head + (f" {'path m':>7} {'A* m':>7} {'path/A*':>7}" if charted else "")]
    for r in rows:
        res = ("GROUNDED" if r.get("grounded") else "COLLISION") if r["collided"] else (
            "arrived" if r["reached_goal"] else "NOT ARRIVED")
        if r["near_miss"] and not r["collided"]:
            res += "*"
        sep = f"{r['min_separation_m']:.0f}" if r["min_separation_m"] is not None else "-"
        eff = f"{r['path_efficiency']:.2f}" if r["path_efficiency"] else "-"
        colregs = f"{r['compliant']}/{r['encounter_count']}"
        line = (f"{r['scenario']:<{width}} {r['targets']:>3} {res:<10} {sep:>9} {eff:>5} {r['time_s'] or 0:>7.0f} "
                f"{colregs:>8}")
        if charted:
            a = r.get("astar_length_m")
            line += (f" {r['path_length_m'] or 0:>7.0f} {a:>7.0f} {r['path_length_m'] / a:>7.2f}" if a else
                     f" {r['path_length_m'] or 0:>7.0f} {'-':>7} {'-':>7}")
        lines.append(line)
    lines.append(f"{s['runs']} runs: {s['collisions']} collisions (rate {s['collision_rate']:.3f}; "
                 f"{s['groundings']} of them groundings), "
                 f"{s['near_misses']} near misses (* under the safe distance), {s['reached_goal']} reached the goal, "
                 f"{s['compliant']}/{s['encounters']} encounters COLREGS-compliant (judged from the tracks)")
    lines.append("by rule: " + ", ".join(f"{k} {v['passed']}/{v['judged']}" for k, v in s["by_rule"].items())
                 + f"; {s['close_quarters']} met at close quarters; {s['reopenings']} re-opened encounters")
    p5 = s.get("separation_p5_over_m")
    lines.append(f"margin: 5th percentile of least separation / m {'-' if p5 is None else f'{p5:.2f}'}; "
                 f"{s.get('reversals', 0)} reversals (a turn back within one manoeuvre time: "
                 f"{100.0 * s.get('reversals', 0) / max(1, s['runs']):.1f} per 100 runs)")
    lines.append(f"steadiness: {s.get('flip_flops', 0)} commands undid the one before ({FLIP_FLOP_AWAY_DEG:.0f} deg "
                 f"or more off it, then back within {FLIP_FLOP_BACK_DEG:.0f} deg) in {s.get('runs_flip_flopping', 0)} runs")
    return "\n".join(lines)


def write(out: Path, results: list[dict], s: dict) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    rows = rows_of(results)
    with open(out / "results.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=CSV_FIELDS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow(r)
    (out / "results.json").write_text(json.dumps({"summary": s, "runs": rows}, indent=1, default=_json))
    return [out / "results.csv", out / "results.json", *plots(out, rows, s)]


def _json(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return str(x)


def plots(out: Path, rows: list[dict], s: dict) -> list[Path]:
    import matplotlib.pyplot as plt

    from usv_guidance.sim.plot import save_png  # sets the Agg backend

    paths = []
    kinds = sorted(s["by_type"])
    fig, ax = plt.subplots(figsize=(7, 4), dpi=100)
    rate = [s["by_type"][k]["runs_ok"] / max(1, s["by_type"][k]["runs"]) for k in kinds]
    comp = [s["by_type"][k]["compliant"] / max(1, s["by_type"][k]["encounters"]) if s["by_type"][k]["encounters"]
            else float("nan") for k in kinds]
    x = range(len(kinds))
    ax.bar([i - 0.2 for i in x], rate, 0.4, label="runs arrived without collision")
    ax.bar([i + 0.2 for i in x], comp, 0.4, label="encounters COLREGS-compliant")
    ax.set_xticks(list(x), kinds, rotation=20, fontsize=8)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("fraction")
    ax.set_title("success and compliance by encounter type", fontsize=9)
    ax.legend(fontsize=7)
    paths.append(save_png(fig, out / "success_by_type.png"))
    seps = [r["min_separation_m"] for r in rows if r["min_separation_m"] is not None]
    safe = rows[0]["safe_distance_m"] if rows else 0.0
    fig, ax = plt.subplots(figsize=(7, 4), dpi=100)
    ax.hist(seps, bins=30, color="tab:blue")
    ax.axvline(safe, color="tab:red", ls="--", label=f"safe distance {safe:.0f} m")
    ax.set_xlabel("minimum separation [m]")
    ax.set_ylabel("runs")
    ax.legend(fontsize=7)
    paths.append(save_png(fig, out / "min_separation.png"))
    effs = [r["path_efficiency"] for r in rows if r["path_efficiency"]]
    fig, ax = plt.subplots(figsize=(7, 4), dpi=100)
    ax.hist(effs, bins=30, color="tab:green")
    ax.set_xlabel("path length / straight-line length")
    ax.set_ylabel("runs")
    paths.append(save_png(fig, out / "path_efficiency.png"))
    return paths
