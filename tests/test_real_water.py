"""The real-water suite in NOAA cell US4MD81M: every passage at its draft arrives, never
grounds, never collides, and keeps the safe distance from the ships it meets; and
``usv-guidance evaluate real-water`` refuses a missing or wrong chart in one line."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from usv_guidance.cli import main
from usv_guidance.eval.real_water import PASSAGES, real_water_scenarios
from usv_guidance.eval.runner import run_suite

ROOT = Path(__file__).resolve().parent.parent
NOAA = ROOT.parent / "shared" / "testdata" / "charts" / "US4MD81M" / "US4MD81M.000"
S58 = ROOT.parent / "shared" / "testdata" / "charts" / "S58" / "AA400002.000"
pytestmark = pytest.mark.skipif(not NOAA.exists() and not os.environ.get("CI"),
                                reason="../shared/testdata is not beside the checkout")

@pytest.fixture(scope="module")
def rows():
    results = run_suite(real_water_scenarios(str(NOAA)), workers=2)
    return {r["scenario"]: r["rows"][0] for r in results}


def test_the_suite_has_every_kind_of_passage_at_both_drafts():
    kinds = {(kind, boat.name) for _, kind, boat, *_ in PASSAGES}
    assert len(PASSAGES) >= 20
    for kind in ("harbour", "channel", "bridge", "crossing", "shoal"):
        assert (kind, "usv") in kinds, kind
    for kind in ("channel", "bridge", "crossing", "shoal"):
        assert (kind, "ship") in kinds, kind


@pytest.mark.slow
@pytest.mark.parametrize("name", [p[0] for p in PASSAGES])
def test_every_passage_arrives_without_grounding_or_collision(rows, name):
    r = rows[name]
    assert not r["grounded"] and not r["collided"]
    assert r["reached_goal"], r
    if r["targets"]:
        assert r["min_separation_m"] >= r["safe_distance_m"], r
    # she sails about as far as A* on her grid, never much further (A* is 8-connected: a little long)
    assert r["path_length_m"] <= 1.25 * r["astar_length_m"], r


def test_evaluate_real_water_needs_the_noaa_cell(capsys):
    assert main(["evaluate", "real-water"]) == 2
    assert "--chart" in capsys.readouterr().err
    assert main(["evaluate", "real-water", "--chart", str(S58)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "US4MD81M" in err[0] and "AA400002" in err[0]


@pytest.mark.slow
def test_the_chart_demo_scenario_sails_in_process(tmp_path):
    """``demo --chart``'s passage, with the in-process planner standing in for the daemon: out of
    Annapolis Roads, past the ferry and the cargo ship, under the Chesapeake Channel span."""
    from usv_guidance.demo import chart_demo_scenario
    from usv_guidance.scenario import load_scenario
    from usv_guidance.sim.world import simulate

    scn = load_scenario(chart_demo_scenario(NOAA, tmp_path))
    assert scn.grid.chart is not None and [v.name for v in scn.vessels] == ["USV", "ferry", "cargo"]
    r = simulate(scn)
    usv = r.vessel("USV")
    assert usv.arrived and not usv.grounded
    assert r.min_separation_m >= scn.safe_distance_m


def test_the_chart_demo_refuses_a_cell_that_does_not_chart_its_waters(tmp_path, capsys):
    assert main(["demo", "--chart", str(S58), "--out-dir", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Annapolis Roads" in err[0] and str(S58) in err[0]
