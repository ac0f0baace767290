"""tools/suite_compare.py: the suites in two checkouts, side by side, and the runs that changed."""

import importlib
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
TOOL = ROOT / "tools" / "suite_compare.py"


@pytest.fixture
def tool(monkeypatch):
    monkeypatch.syspath_prepend(str(ROOT / "tools"))
    return importlib.import_module("suite_compare")


def _run(scenario, vessel, *, arrived=True, near=False, collided=False, sep=50.0):
    return {"scenario": scenario, "vessel": vessel, "reached_goal": arrived, "near_miss": near, "collided": collided,
            "min_separation_m": sep}


def test_a_run_that_no_longer_arrives_or_comes_under_m_is_named_with_its_separation(tool):
    before = {"runs": [_run("a", "OWN"), _run("b", "OWN"), _run("c", "OWN", near=True, sep=29.0)]}
    after = {"runs": [_run("a", "OWN", arrived=False), _run("b", "OWN"), _run("c", "OWN", sep=31.0),
                      _run("d", "T1")]}
    assert tool.changed_runs(before, after) == [
        "a:OWN: clear -> late (least separation 50.0 -> 50.0 m)",
        "c:OWN: under m -> clear (least separation 29.0 -> 31.0 m)",
        "d:T1: (not run before) -> clear",
    ]


def test_every_suite_scale_and_world_asked_for_is_run_and_trafficgen_only_at_its_own_scales(tool):
    made = tool.runs_to_make(["imazu", "trafficgen"], ["usv", "model"], ("still", "sea"), 1000, 3, Path("/tg"))
    assert [label for label, _ in made] == ["imazu usv still", "imazu usv sea", "imazu model still",
                                            "imazu model sea", "trafficgen usv still", "trafficgen usv sea"]
    assert made[1][1] == ["imazu", "--scale", "usv", "--sea", "3"]
    assert made[5][1] == ["trafficgen", "/tg", "--scale", "usv", "--sea", "3"]


def test_the_same_checkout_twice_gives_the_same_figures_and_no_changed_run(tmp_path):
    """The simulator is deterministic: a checkout against itself shows no "->" anywhere."""
    out = subprocess.run([sys.executable, str(TOOL), "--before", str(ROOT), "--after", str(ROOT), "--suites", "imazu",
                          "--scales", "model", "--world", "still", "--workers", "1", "--out", str(tmp_path / "o"),
                          "--markdown", str(tmp_path / "c.md")], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    row = next(line for line in out.stdout.splitlines() if "imazu model still" in line)
    assert "rows 22; collisions 0;" in row and "->" not in row
    assert "changed outcome" not in out.stdout
    md = (tmp_path / "c.md").read_text()
    assert "| imazu model still | 22 | 0 |" in md


def test_a_folder_that_is_no_checkout_is_refused_by_name(tmp_path):
    out = subprocess.run([sys.executable, str(TOOL), "--before", str(tmp_path), "--suites", "imazu"], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2
    assert f"{tmp_path}: not a usv-guidance checkout" in out.stderr.strip().splitlines()[-1]
    assert "Traceback" not in out.stderr


def test_bench_compare_refuses_a_folder_that_is_no_checkout_by_name_too(tmp_path):
    """The same check (benchtable.checkout_problem): it used to end in a FileNotFoundError traceback."""
    out = subprocess.run([sys.executable, str(ROOT / "tools" / "bench_compare.py"), "--before", str(tmp_path / "none"),
                          "--runs", "1", "--figure", "x", "([0-9]+)", "--", "tools/bench_planner.py"], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2
    assert f"{tmp_path / 'none'}: not a usv-guidance checkout" in out.stderr.strip().splitlines()[-1]
    assert "Traceback" not in out.stderr
