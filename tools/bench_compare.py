#!/usr/bin/env python3
"""Before and after in the same minutes: run one benchmark in two checkouts, alternating.

This VM's speed swings 1.8x within minutes, so a figure measured before a change and one
measured after it, an hour apart, say nothing. This runs ``COMMAND`` (a tool path and its
arguments, relative to each checkout) in ``--before`` and ``--after`` in turn, ``--runs``
times each (before, after, before, after, ...), takes each figure named by ``--figure``
(a label and a regular expression whose first group is the number) from every run's output,
and prints -- or with ``--markdown FILE`` writes -- one table: each run's figures, the means
and after / before.

    python tools/bench_compare.py --before /tmp/old --after . --runs 2 \\
        --figure "1000 random, s" "random encounters .*?: ([0-9.]+) s" \\
        --markdown docs/bench/compare.md -- tools/bench_eval.py --random 1000

Each checkout runs with its own directory first on ``PYTHONPATH`` (the same interpreter and
installed dependencies for both).
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from benchtable import Table, commit, refuse_non_checkouts, run_in_checkout


def figures(output: str, wanted: list[tuple[str, re.Pattern]], where: str) -> list[float]:
    out = []
    for label, pattern in wanted:
        m = pattern.search(output)
        if m is None:
            raise SystemExit(f"bench_compare: figure {label!r} ({pattern.pattern}) not found in the output of {where}")
        try:
            out.append(float(m.group(1)))
        except (IndexError, ValueError):
            raise SystemExit(f"bench_compare: figure {label!r}: {pattern.pattern} found {m.group(0)!r} in the output of "
                             f"{where}, whose first group is no number") from None
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="run one benchmark in two checkouts, alternating, and compare its figures")
    ap.add_argument("--before", type=Path, required=True, help="the checkout before the change")
    ap.add_argument("--after", type=Path, default=Path("."), help="the checkout after it (default: here)")
    ap.add_argument("--runs", type=int, default=2, help="runs in each checkout (default 2)")
    ap.add_argument("--figure", nargs=2, action="append", metavar=("LABEL", "REGEX"), required=True,
                    help="a figure: its label and a regular expression whose first group is the number")
    ap.add_argument("--markdown", type=Path, metavar="FILE", help="also write the table as Markdown with the machine")
    ap.add_argument("command", nargs="+", help="the tool and its arguments, after --")
    args = ap.parse_args(argv)
    if args.runs < 1:
        ap.error("--runs must be at least 1")
    wanted = []
    for label, regex in args.figure:
        try:
            wanted.append((label, re.compile(regex)))
        except re.error as exc:
            ap.error(f"--figure {label!r}: not a regular expression ({exc})")
    sides = {"before": args.before.resolve(), "after": args.after.resolve()}
    refuse_non_checkouts(ap, sides.values())
    names = {side: f"{side} ({commit(path)})" for side, path in sides.items()}
    table = Table(f"Before and after, alternating: {' '.join(args.command)}")
    got: dict[str, list[list[float]]] = {"before": [], "after": []}
    for k in range(args.runs):
        for side, path in sides.items():
            values = figures(run_in_checkout("bench_compare", path, args.command), wanted, names[side])
            got[side].append(values)
            print(f"run {k + 1} {names[side]}: " + ", ".join(f"{lab} {v:g}" for (lab, _), v in zip(wanted, values)),
                  flush=True)
            table.row(f"run {k + 1}, {names[side]}", ", ".join(f"{lab} {v:g}" for (lab, _), v in zip(wanted, values)), "")
    for q, (label, _) in enumerate(wanted):
        before = sum(r[q] for r in got["before"]) / args.runs
        after = sum(r[q] for r in got["after"]) / args.runs
        ratio = after / before if before else float("nan")
        print(f"{label}: mean before {before:g}, after {after:g}, after / before {ratio:.3f}")
        table.row(f"{label}: mean before / after", f"{before:g} / {after:g}", "")
        table.row(f"{label}: after / before", f"{ratio:.3f}", "")
    table.write(args.markdown)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
