#!/usr/bin/env python3
"""Fingerprints of the planner's decisions, for a refactor that must not change one.

Prints one SHA-256 prefix per suite: the full simulation record (every vessel's track --
time, position, heading, speed each step -- and encounter log, ``SimResult.to_json``) of

* ``random``: 120 random encounters with obstacles (seed 11, mixed, USV scale);
* ``imazu``: the 22 Imazu cases at each of the three scales (66 runs);
* ``rows``: the evaluation rows ``evaluate`` writes for 100 random encounters (seed 5) at
  each scale (300 runs).

Run it on the commit before a change and after it; equal lines mean equal decisions.

    python tools/decision_hash.py [--workers 2] [--suite random imazu rows]
"""

from __future__ import annotations

import argparse
import hashlib
import json
from concurrent.futures import ProcessPoolExecutor

from usv_guidance.eval.imazu import imazu_scenarios
from usv_guidance.eval.random_suite import random_scenarios
from usv_guidance.eval.runner import run_one
from usv_guidance.eval.scales import SCALES
from usv_guidance.scenario import parse_scenario
from usv_guidance.sim.world import simulate


def _record(spec: dict) -> str:
    return json.dumps(simulate(parse_scenario(spec)).to_json(), sort_keys=True, default=str)


def _rows(spec: dict) -> str:
    return json.dumps(run_one(spec), sort_keys=True, default=str)


def suites() -> dict:
    return {
        "random": (_record, random_scenarios(120, 11, "mixed", True, SCALES["usv"])),
        "imazu": (_record, [s for name in ("ship", "usv", "model") for s in imazu_scenarios(SCALES[name])]),
        "rows": (_rows, [s for name in ("ship", "usv", "model") for s in random_scenarios(100, 5, scale=SCALES[name])]),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--suite", nargs="*", default=["random", "imazu", "rows"])
    args = ap.parse_args()
    all_ = suites()
    with ProcessPoolExecutor(args.workers) as pool:
        for name in args.suite:
            fn, specs = all_[name]
            h = hashlib.sha256()
            for text in pool.map(fn, specs, chunksize=4):
                h.update(text.encode())
            print(f"{name:7s} {len(specs):4d} runs  {h.hexdigest()[:16]}", flush=True)


if __name__ == "__main__":
    main()
