"""The demo's first run on a fresh checkout, compile included: what a newcomer waits for.

    python tools/bench_first_run.py [--runs N] [-- DEMO FLAGS...]

Each run copies the committed source (``git archive HEAD``) to a temporary directory, so
numba's cache (``__pycache__`` beside the sources) is empty, and runs ``usv-guidance demo``
there with that copy first on the path, as a fresh clone's first ``demo`` would. It prints
the kernels' compile time (the demo says it), the whole run's wall time, and the machine's
load before and after (the figure means something on idle cores only; the issue's target
is 60 s on 2 idle cores)."""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def one_run(demo_flags: list[str]) -> tuple[float, float | None, str]:
    with tempfile.TemporaryDirectory(prefix="first-run-") as tmp:
        src = Path(tmp) / "src"
        src.mkdir()
        archive = subprocess.run(["git", "-C", str(ROOT), "archive", "HEAD"], check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(src)], input=archive, check=True)
        env = {**os.environ, "PYTHONPATH": str(src)}
        t0 = time.monotonic()
        out = subprocess.run([sys.executable, "-m", "usv_guidance.cli", "demo", "--out-dir", str(Path(tmp) / "out"),
                              *demo_flags], cwd=src, env=env, capture_output=True, text=True)
        wall = time.monotonic() - t0
        m = re.search(r"compiled the planner's kernels in (\d+) s", out.stdout)
        ended = next((ln for ln in out.stdout.splitlines() if ln.startswith("ended:")), out.stderr.strip()[-200:])
        return wall, float(m.group(1)) if m else None, ended


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=1)
    p.add_argument("demo_flags", nargs="*", help="flags for usv-guidance demo (after --)")
    args = p.parse_args(argv)
    print(f"machine: {os.cpu_count()} cores, load {os.getloadavg()[0]:.2f} before; demo {' '.join(args.demo_flags)}")
    for k in range(args.runs):
        wall, compiled, ended = one_run(args.demo_flags)
        print(f"run {k + 1}: {wall:.1f} s in all, kernels compiled in "
              f"{'?' if compiled is None else f'{compiled:.0f}'} s; {ended}")
    print(f"load {os.getloadavg()[0]:.2f} after")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
