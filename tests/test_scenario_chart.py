"""Scenarios in a chart: positions in degrees, the grid sized round them, the chart's
dangers as rocks (with a margin for the planner, without it for grounding), tracks in
degrees, and bad [chart] tables in one line."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
import shapely

from usv_guidance.cli import main
from usv_guidance.errors import ScenarioError
from usv_guidance.scenario import load_scenario
from usv_guidance.sim.world import simulate

ROOT = Path(__file__).resolve().parent.parent
NOAA = ROOT.parent / "shared" / "testdata" / "charts" / "US4MD81M" / "US4MD81M.000"
pytestmark = pytest.mark.skipif(not NOAA.exists() and not os.environ.get("CI"),
                                reason="../shared/testdata is not beside the checkout")


def write(tmp_path: Path, chart: str, vessels: str, name="s", extra="") -> Path:
    p = tmp_path / f"{name}.toml"
    p.write_text(f'name = "{name}"\nmax_time_s = 4000.0\nsafe_distance_m = 50.0\ncollision_distance_m = 5.0\n'
                 f"{extra}[chart]\n{chart}\n{vessels}")
    return p


USV = '''[[vessel]]
name = "usv"
start_deg = [38.9300, -76.4000]
goal_deg = [38.9400, -76.4300]
speed_mps = 2.0
max_turn_rate_deg_s = 15.0
'''


def test_a_scenario_in_the_chart_sizes_its_grid_and_projects_degrees(tmp_path):
    # the cell named relative to the scenario file
    rel = os.path.relpath(NOAA, tmp_path)
    scn = load_scenario(write(tmp_path, f'enc = ["{rel}"]\ndraft_m = 0.5', USV))
    g = scn.grid
    assert g.geo_origin == (38.93, -76.40) and g.cell_size_m == 10.0
    v = scn.vessels[0]
    assert v.start_m == pytest.approx((0.0, 0.0), abs=1e-6)
    e, n = v.goal_m
    assert e == pytest.approx(-2598, abs=5) and n == pytest.approx(1110, abs=5)
    # the box round start and goal (and the coarse way between them: open water here, so about the
    # straight leg, within a coarse cell of it) plus 500 m
    assert e - 500.0 - 200.0 <= g.origin_m[0] <= e - 500.0 and -500.0 - 200.0 <= g.origin_m[1] <= -500.0
    assert g.width * g.cell_size_m >= abs(e) + 1000.0 and g.height * g.cell_size_m >= n + 1000.0
    # the margin: her turning radius at 2 m/s and 15 deg/s (7.6 m) is under a cell: one cell
    assert g.chart.margin_m == pytest.approx(10.0)


@pytest.mark.slow
def test_the_planner_keeps_the_margin_and_she_grounds_only_on_the_chart(tmp_path):
    # draft 1.5 m + clearance 0.5 m: the 1.8-3.6 m band is too shallow to plan through (2.0 m) but she
    # would not touch it (1.5 m); the 0.0-1.8 m band she would
    scn = load_scenario(write(tmp_path, f'enc = ["{NOAA}"]\ndraft_m = 1.5\nukc_m = 0.5\nmargin_m = 40.0', USV))
    planned, hard = scn.grid.build(), scn.grid.build_hard()
    assert (hard.occupied <= planned.occupied).all()         # the margin and the clearance only add rocks
    store = scn.grid.chart.store(scn.grid.geo_origin)
    ix, iy = np.meshgrid(np.arange(0, planned.width, 3), np.arange(0, planned.height, 3), indexing="ij")
    e, n = planned.cell2world(ix.ravel(), iy.ravel())
    details = [c.detail for c in store.classify_m(e, n)]
    band = np.array([d == "depth area 1.8-3.6 m" for d in details])
    deep = np.array([d.startswith("depth area") and float(d.split()[2].split("-")[0]) >= 2.0 for d in details])
    assert band.sum() > 20 and deep.sum() > 20
    assert planned.is_occupied(e[band], n[band]).all()
    # cells of the band farther than a cell from any other area are not ground for her
    blocking = shapely.STRtree(store.geoms_m[store.blocks & (store.features.detail != "depth area 1.8-3.6 m")])
    clear = np.ones(len(e), dtype=bool)
    clear[blocking.query(shapely.points(e, n), predicate="dwithin", distance=2 * planned.cell_size_m)[0]] = False
    assert (band & clear).sum() > 10
    assert not hard.is_occupied(e[band & clear], n[band & clear]).any()
    # deep water 40 m (the margin) and a cell from every danger is free to the planner
    far = np.ones(len(e), dtype=bool)
    every = shapely.STRtree(store.geoms_m[store.blocks])
    far[every.query(shapely.points(e, n), predicate="dwithin", distance=40.0 + 2 * planned.cell_size_m)[0]] = False
    assert (deep & far).sum() > 10 and not planned.is_occupied(e[deep & far], n[deep & far]).any()


def test_she_sails_in_the_chart_and_the_json_has_tracks_in_degrees(tmp_path):
    path = write(tmp_path, f'enc = ["{NOAA}"]\ndraft_m = 0.5', USV)
    out = tmp_path / "r.json"
    assert main(["simulate", str(path), "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    v = data["vessels"][0]
    assert v["reached_goal"] and not v["grounded"]
    first, last = v["track_deg"][0], v["track_deg"][-1]
    assert first[:3] == [0.0, 38.93, -76.4]
    assert last[1] == pytest.approx(38.94, abs=2e-4) and last[2] == pytest.approx(-76.43, abs=2e-4)
    assert len(v["track_deg"]) == len(v["track"])


def test_a_boat_driven_over_the_shoal_grounds(tmp_path):
    # a straight boat (no planner) sailing from deep water across Greenbury Point's 0.0-1.8 m shoal
    boat = '''[[vessel]]
name = "blind"
start_deg = [38.9500, -76.4000]
goal_deg = [38.9650, -76.4700]
speed_mps = 8.0
guidance = "straight"
[[vessel]]
name = "usv"
start_deg = [38.9300, -76.4000]
goal_deg = [38.9400, -76.4300]
speed_mps = 2.0
'''
    # a straight ship may sail off a chart scenario's grid, which holds the guided vessels' waters: this
    # grid is given, and holds the shoal
    grid = "[grid]\ngeo_origin = [38.95, -76.40]\norigin_m = [-7000.0, -3000.0]\nwidth = 800\nheight = 600"
    scn = load_scenario(write(tmp_path, f'enc = ["{NOAA}"]\ndraft_m = 1.0\n{grid}', boat))
    r = simulate(scn)
    assert r.vessel("blind").grounded and not r.vessel("usv").grounded


@pytest.mark.parametrize("chart, vessels, says", [
    ('enc = ["nope/X.000"]\ndraft_m = 1.0', USV, "chart.enc: "),
    ('enc = []\ndraft_m = 1.0', USV, "chart.enc: must be a list"),
    (f'enc = ["{NOAA}"]', USV, "chart.draft_m: is required"),
    (f'enc = ["{NOAA}"]\ndraft_m = 1.0\ncolour = "red"', USV, "chart.colour: unknown key"),
    (f'enc = ["{NOAA}"]\ndraft_m = 1.0', USV.replace("start_deg = [38.9300, -76.4000]", "start_deg = [12.0, 40.0]")
     .replace("goal_deg = [38.9400, -76.4300]", "goal_deg = [12.01, 40.01]"), "no cell of the chart"),
    (f'enc = ["{NOAA}"]\ndraft_m = 1.0', USV.replace("start_deg = [38.9300, -76.4000]", "start_deg = [38.9782, -76.4822]"),
     "vessel[0].start_m: "),
    (f'enc = ["{NOAA}"]\ndraft_m = 1.0', USV.replace("start_deg", "start_m = [0.0, 0.0]\nstart_deg"),
     "give start_deg or start_m"),
    (f'enc = ["{NOAA}"]\ndraft_m = 1.0', USV.replace("start_deg = [38.9300, -76.4000]", "start_deg = [98.0, 0.0]"),
     "vessel[0].start_deg"),
])
def test_bad_chart_tables_get_one_line(tmp_path, capsys, chart, vessels, says):
    path = write(tmp_path, chart, vessels)
    with pytest.raises(ScenarioError):
        load_scenario(path)
    assert main(["simulate", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0] and says in err[0], err


def test_the_sitl_grounds_her_where_the_chart_is_too_shallow_for_her_draft(tmp_path):
    """``usv-sitl`` on a scenario with a [chart], and with ``--chart`` on one without: in deep
    water she floats, on the 0.0-1.8 m shoal off Greenbury Point she grounds and says so."""
    import dataclasses

    from sitl_bridge.cli import Sitl
    from usv_guidance.charts.scenario_chart import ChartSpec
    from usv_guidance.geo import LocalFrame

    grid = ('[grid]\ncell_size_m = 10.0\nwidth = 1200\nheight = 800\norigin_m = [-8000.0, -2000.0]\n'
            'geo_origin = [38.93, -76.40]\n')
    boat = ('[[vessel]]\nname = "usv"\nstart_m = [0.0, 0.0]\ngoal_m = [-2598.0, 1110.0]\nspeed_mps = 2.0\n'
            'guidance = "mavlink"\n')
    charted = write(tmp_path, f'enc = ["{NOAA}"]\ndraft_m = 1.0\n{grid}', boat, name="charted")
    plain = tmp_path / "plain.toml"
    plain.write_text('name = "plain"\nsafe_distance_m = 50.0\ncollision_distance_m = 5.0\n' + grid + boat)
    for sitl in (Sitl(charted), Sitl(plain, chart=ChartSpec((str(NOAA),), 1.0))):
        frame = LocalFrame(*sitl.scenario.grid.geo_origin)
        for _ in range(5):
            sitl.advance()
        assert not sitl.grounded
        ap = sitl.autopilot
        ap.state = dataclasses.replace(ap.state, **dict(zip(("east_m", "north_m"),
                                                                frame.geodetic2enu(38.9650, -76.4700))))
        sitl.advance()
        assert sitl.grounded and "GROUNDED" in ap.statustexts[-1][-1]
