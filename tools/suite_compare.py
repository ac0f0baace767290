#!/usr/bin/env python3
"""Decisions before and after a change: every evaluation suite in two checkouts, side by side.

A change to the decision layer is judged by the suites, not by bit identity (issue 29): this
runs ``usv-guidance evaluate`` for each suite, scale and world in ``--before`` and in
``--after`` and prints -- or with ``--markdown FILE`` writes -- one table, each figure as
"before -> after": collisions, runs under the safe distance, arrivals, judged compliance, the
5th percentile of least separation / m, reversals per 100 runs and the command's flip-flops.
Under it, per suite, every run whose outcome changed (arrived / late, clear / under m /
collided), so that a regression is a run to look at, not a number.

    git worktree add /tmp/base main
    python tools/suite_compare.py --before /tmp/base --after . --markdown compare.md
    python tools/suite_compare.py --before /tmp/base --suites imazu trafficgen --scales usv --world sea

The simulator is deterministic: the figures do not depend on the machine or its load, so
unlike ``bench_compare.py`` nothing is alternated or repeated (wall times are not compared).
Each checkout runs with its own directory first on ``PYTHONPATH`` (the same interpreter and
installed dependencies for both). With the defaults (every suite, 3 scales, still and sea,
1000 random encounters) a side takes about 20 minutes on 2 idle cores.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from benchtable import _cpu_model, _load, commit, refuse_non_checkouts, run_in_checkout

SUITES = ("imazu", "random", "trafficgen")
SCALES = ("ship", "usv", "model")
TRAFFICGEN_SCALES = ("ship", "usv")   # the 55 situations' own scale table: a ferry and its Froude-scaled USV
CLI = "import sys; from usv_guidance.cli import main; sys.exit(main(sys.argv[1:]))"


def runs_to_make(suites, scales, worlds, count: int, seed: int, trafficgen: Path) -> list[tuple[str, list[str]]]:
    """(label, ``evaluate`` arguments) for every suite x scale x world asked for, in that order."""
    out = []
    for suite in suites:
        for scale in scales:
            if suite == "trafficgen" and scale not in TRAFFICGEN_SCALES:
                continue
            for world in worlds:
                argv = {"imazu": ["imazu"], "random": ["random", "--count", str(count), "--seed", str(seed)],
                        "trafficgen": ["trafficgen", str(trafficgen)]}[suite] + ["--scale", scale]
                if world == "sea":
                    argv += ["--sea", str(seed)]
                out.append((f"{suite} {scale} {world}", argv))
    return out


def evaluate(checkout: Path, argv: list[str], out: Path, workers: int) -> dict:
    """One suite in ``checkout``: its results.json (``summary`` and ``runs``)."""
    run_in_checkout("suite_compare", checkout,
                    ["-c", CLI, "evaluate", *argv, "--no-plots", "--workers", str(workers), "--out", str(out)])
    return json.loads((out / "results.json").read_text())


def figures(result: dict) -> dict[str, str]:
    """A suite's figures as the table shows them."""
    s = result["summary"]
    runs = max(1, s["runs"])
    p5 = s.get("separation_p5_over_m")
    return {"rows": str(s["runs"]), "collisions": str(s["collisions"]),
            "under m": f"{s['near_misses']} ({100.0 * s['near_misses'] / runs:.1f} %)",
            "arrived": str(s["reached_goal"]),
            "compliant": f"{s['compliant']}/{s['encounters']} ({100.0 * s['compliant'] / max(1, s['encounters']):.1f} %)",
            "p5 sep / m": "-" if p5 is None else f"{p5:.2f}",
            "reversals / 100 runs": f"{100.0 * s.get('reversals', 0) / runs:.0f}",
            "flip-flops": str(s.get("flip_flops", 0))}


def outcome(run: dict) -> str:
    """A run's outcome in a word: collided, under m, late (not arrived in its time) or clear."""
    if run["collided"]:
        return "collided"
    if run["near_miss"]:
        return "under m"
    return "clear" if run["reached_goal"] else "late"


def changed_runs(before: dict, after: dict) -> list[str]:
    """Every run (scenario:vessel) whose outcome differs, as "name: before -> after"."""
    was = {f"{r['scenario']}:{r['vessel']}": r for r in before["runs"]}
    out = []
    for r in after["runs"]:
        key = f"{r['scenario']}:{r['vessel']}"
        old = was.get(key)
        if old is None:
            out.append(f"{key}: (not run before) -> {outcome(r)}")
        elif outcome(old) != outcome(r):
            out.append(f"{key}: {outcome(old)} -> {outcome(r)} (least separation {old['min_separation_m']:.1f} -> "
                       f"{r['min_separation_m']:.1f} m)")
    return out


def report(labels: list[str], before: list[dict], after: list[dict], names: tuple[str, str], markdown: bool) -> str:
    heads = list(figures(before[0]))
    lines = []
    if markdown:
        lines += [f"### Suites before and after: {names[0]} -> {names[1]}", "",
                  f"Measured on {_cpu_model()}, {os.cpu_count()} logical cores (load {_load()} at the end; the "
                  f"figures do not depend on it); `{' '.join([Path(sys.argv[0]).name] + sys.argv[1:])}`.", "",
                  "| suite | " + " | ".join(heads) + " |", "|---" * (len(heads) + 1) + "|"]
    else:
        lines.append(f"suites, before -> after: {names[0]} -> {names[1]}")
    for label, b, a in zip(labels, before, after):
        fb, fa = figures(b), figures(a)
        cells = [fb[h] if fb[h] == fa[h] else f"{fb[h]} -> {fa[h]}" for h in heads]
        if markdown:
            lines.append(f"| {label} | " + " | ".join(cells) + " |")
        else:
            lines.append(f"  {label:22s} " + "; ".join(f"{h} {c}" for h, c in zip(heads, cells)))
    for label, b, a in zip(labels, before, after):
        changed = changed_runs(b, a)
        if not changed:
            continue
        if markdown:
            lines += ["", f"**{label}**: {len(changed)} run(s) changed outcome:", ""] + [f"- {c}" for c in changed]
        else:
            lines += [f"{label}: {len(changed)} run(s) changed outcome"] + [f"    {c}" for c in changed]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="run the evaluation suites in two checkouts and compare their figures "
                                             "and the runs whose outcome changed")
    ap.add_argument("--before", type=Path, required=True, help="the checkout before the change")
    ap.add_argument("--after", type=Path, default=Path("."), help="the checkout after it (default: here)")
    ap.add_argument("--suites", nargs="+", choices=SUITES, default=list(SUITES), help="default: all three")
    ap.add_argument("--scales", nargs="+", choices=SCALES, default=list(SCALES),
                    help="default: all three (trafficgen runs at ship and usv only)")
    ap.add_argument("--world", choices=("still", "sea", "both"), default="both", help="default: both")
    ap.add_argument("--count", type=int, default=1000, help="random suite: encounters (default 1000)")
    ap.add_argument("--seed", type=int, default=1, help="random suite and the sea: the seed (default 1)")
    ap.add_argument("--trafficgen", type=Path, default=Path("../shared/testdata/trafficgen"),
                    help="the maritime-schema situations (default ../shared/testdata/trafficgen, from here)")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="processes per suite (default: one per core)")
    ap.add_argument("--out", type=Path, default=Path("eval_out/compare"), help="where each suite's results go")
    ap.add_argument("--markdown", type=Path, metavar="FILE", help="also write the table as Markdown")
    args = ap.parse_args(argv)
    if args.count < 1 or args.workers < 1:
        ap.error("--count and --workers must be at least 1")
    if "trafficgen" in args.suites and not args.trafficgen.is_dir():
        ap.error(f"--trafficgen {args.trafficgen}: no such folder")
    sides = (args.before.resolve(), args.after.resolve())
    refuse_non_checkouts(ap, sides)
    worlds = ("still", "sea") if args.world == "both" else (args.world,)
    made = runs_to_make(args.suites, args.scales, worlds, args.count, args.seed, args.trafficgen.resolve())
    results: tuple[list[dict], list[dict]] = ([], [])
    for label, suite_argv in made:
        for k, side in enumerate(sides):
            where = args.out.resolve() / ("before" if k == 0 else "after") / label.replace(" ", "-")
            print(f"{'before' if k == 0 else 'after '}: {label} ...", file=sys.stderr, flush=True)
            results[k].append(evaluate(side, suite_argv, where, args.workers))
    names = (f"{sides[0].name} ({commit(sides[0])})", f"{sides[1].name} ({commit(sides[1])})")
    labels = [label for label, _ in made]
    print(report(labels, results[0], results[1], names, markdown=False), end="")
    if args.markdown:
        args.markdown.parent.mkdir(parents=True, exist_ok=True)
        args.markdown.write_text(report(labels, results[0], results[1], names, markdown=True))
        print(f"wrote {args.markdown}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
