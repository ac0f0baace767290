"""Benchmark figures as a Markdown table with the machine they ran on.

Each benchmark tool that takes ``--markdown FILE`` collects its figures in a ``Table`` and
writes them there: a heading, the machine (CPU, cores, load when it started and ended,
Python, NumPy, numba, the commit and whether the checkout was clean, the UTC time), then one
row per figure with its target and verdict. The docs include these files as written
(``docs/bench/``), so a figure is never copied into prose by hand.

    table = Table("planner step")
    table.row("global mode, 20 targets", 84, "us", target="<= 50", ok=False)
    table.write(Path("docs/bench/planner.md"))
"""

from __future__ import annotations

import datetime
import os
import platform
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def commit(checkout: Path | None = None) -> str:
    """The checkout's short commit (this one's by default), and whether its tracked files differ
    from it: a figure of a tree that changed under the run says so."""
    here = checkout or Path(__file__).resolve().parent.parent
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=here, capture_output=True, text=True,
                             timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=here, capture_output=True,
                               text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return f"{rev}{' (with uncommitted changes)' if dirty else ''}" if rev else "unknown"


def checkout_problem(checkout: Path) -> str | None:
    """Why ``checkout`` cannot be run as a usv-guidance checkout (a one-line message), or None."""
    if not (checkout / "usv_guidance" / "__init__.py").is_file():
        return f"{checkout}: not a usv-guidance checkout (no usv_guidance/__init__.py)"
    return None


def refuse_non_checkouts(ap, checkouts) -> None:
    """``ap.error`` (one line, exit 2) for the first of ``checkouts`` that is no usv-guidance checkout."""
    for checkout in checkouts:
        problem = checkout_problem(checkout)
        if problem:
            ap.error(problem)


def run_in_checkout(tool: str, checkout: Path, argv: list[str]) -> str:
    """``python ARGV`` in ``checkout`` with its directory first on ``PYTHONPATH`` (this interpreter
    and its installed dependencies for every checkout): its standard output, or an exit naming
    ``tool``, the command, the checkout and the last line the command wrote to stderr."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(checkout), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep))
    proc = subprocess.run([sys.executable, *argv], cwd=checkout, env=env, capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"{tool}: {' '.join(argv)} failed in {checkout} (exit {proc.returncode}): "
                         f"{(proc.stderr.strip().splitlines() or ['no message'])[-1]}")
    return proc.stdout


def _versions() -> str:
    import numba
    import numpy

    return f"Python {platform.python_version()}, NumPy {numpy.__version__}, numba {numba.__version__}"


def _load() -> str:
    try:
        return "{:.2f} / {:.2f} / {:.2f}".format(*os.getloadavg())
    except OSError:
        return "unknown"


@dataclass
class Table:
    title: str
    rows: list[tuple[str, str, str, str]] = field(default_factory=list)
    started_load: str = field(default_factory=_load)
    started_utc: str = field(default_factory=lambda: datetime.datetime.now(datetime.timezone.utc)
                             .strftime("%Y-%m-%d %H:%M UTC"))

    def row(self, figure: str, value: float | str, unit: str, *, target: str = "", ok: bool | None = None) -> None:
        shown = value if isinstance(value, str) else (f"{value:.1f}" if abs(value) < 100 else f"{value:.0f}")
        verdict = "" if ok is None else ("meets" if ok else "misses")
        self.rows.append((figure, f"{shown} {unit}".strip(), target, verdict))

    def markdown(self) -> str:
        lines = [f"### {self.title}", "",
                 f"Measured {self.started_utc} on {_cpu_model()}, {os.cpu_count()} logical cores; load average "
                 f"(1/5/15 min) {self.started_load} at the start, {_load()} at the end; {_versions()}; "
                 f"commit {commit()}; `{' '.join([Path(sys.argv[0]).name] + sys.argv[1:])}`.", "",
                 "| figure | measured | target | verdict |", "|---|---|---|---|"]
        lines += [f"| {f} | {v} | {t} | {ok} |" for f, v, t, ok in self.rows]
        return "\n".join(lines) + "\n"

    def write(self, path: Path | None) -> None:
        if path is None:
            return
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(self.markdown())
        print(f"wrote {path}")
