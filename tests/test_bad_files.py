"""Hardening (issue 12, "bad files"): every file of the attack list is refused before anything
is allocated or run, with exit 2 and one line that names the file and the field."""

import copy
import json

import pytest

from usv_guidance.cli import main
from usv_guidance.limits import MAX_GRID_CELLS

SCENARIO = """
name = "ok"
dt_s = 1.0
max_time_s = 600.0
[grid]
width = 20
height = 20
obstacles = [[11, 12]]
[[vessel]]
name = "USV1"
start_m = [0.5, 0.5]
goal_m = [19.5, 19.5]
speed_mps = 1.0
"""

SCENARIO_EDITS = [
    ("width = 20\nheight = 20", "width = 30000\nheight = 30000", "grid", "900,000,000 cells would need about 36.9 GB"),
    ("width = 20\nheight = 20", "width = 1000000\nheight = 1000000", "grid", "1,000,000,000,000 cells"),
    ("speed_mps = 1.0", "speed_mps = 1e300", "vessel[0].speed_mps", "must be at most 100"),
    ("dt_s = 1.0", "dt_s = 1e-9", "max_time_s", "6e+11 steps; the limit is 1,000,000"),
    ("max_time_s = 600.0", "max_time_s = 1e9", "max_time_s", "1e+09 steps"),
    ("obstacles = [[11, 12]]", "obstacles = [[11, 12]]\nobstacle_circles = [[nan, 5.0, 1.0]]",
     "grid.obstacle_circles[0] centre", "must be finite"),
    ("obstacles = [[11, 12]]", "obstacles = [[11, 12]]\nobstacle_circles = [[5.0, 5.0, inf]]",
     "grid.obstacle_circles[0] radius_m", "must be finite"),
    ("speed_mps = 1.0", "speed_mps = 1.0\nmax_turn_rate_deg_s = 1e9", "vessel[0].max_turn_rate_deg_s", "at most 3600"),
    ("speed_mps = 1.0", "speed_mps = 1.0\nheading_deg = inf", "vessel[0].heading_deg", "finite"),
]


def refused(capsys, argv) -> str:
    """Run the CLI; it must exit 2 with exactly one line on stderr and no traceback."""
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert "Traceback" not in err[0]
    return err[0]


@pytest.mark.parametrize("old,new,field,words", SCENARIO_EDITS, ids=[e[1].splitlines()[-1][:30] for e in SCENARIO_EDITS])
def test_a_bad_scenario_is_refused_in_one_line(tmp_path, capsys, old, new, field, words):
    assert old in SCENARIO
    path = tmp_path / "bad.toml"
    path.write_text(SCENARIO.replace(old, new))
    line = refused(capsys, ["simulate", str(path)])
    assert f"bad.toml: {field}: " in line and words in line, line


def test_arrays_nested_10000_deep_are_refused_not_a_recursion_error(tmp_path, capsys):
    deep = "[" * 10_000 + "]" * 10_000
    toml = tmp_path / "deep.toml"
    toml.write_text(f'name = "deep"\nx = {deep}\n')
    assert "deep.toml: arrays or tables nested too deeply" in refused(capsys, ["simulate", str(toml)])
    plan = tmp_path / "deep.plan"
    plan.write_text('{"fileType": "Plan", "x": ' + deep + "}")
    assert "deep.plan: arrays or objects nested too deeply" in refused(capsys, ["mission", str(plan)])
    config = tmp_path / "deep_config.toml"
    config.write_text(f"x = {deep}\n")
    assert "deep_config.toml: arrays or tables nested too deeply" in refused(
        capsys, ["run", "--connect", "udpin:127.0.0.1:14999", "--config", str(config), "--max-time-s", "0.1"])


def test_the_grid_limit_is_checked_before_anything_is_allocated(tmp_path, capsys):
    """A grid one row over the limit is refused; the limit itself is accepted."""
    side = int(MAX_GRID_CELLS ** 0.5)
    ok = tmp_path / "ok.toml"
    ok.write_text(SCENARIO.replace("width = 20\nheight = 20", f"width = {side}\nheight = {side}")
                  .replace("max_time_s = 600.0", "max_time_s = 1.0"))
    assert main(["simulate", str(ok)]) == 0
    capsys.readouterr()
    over = tmp_path / "over.toml"
    over.write_text(SCENARIO.replace("width = 20\nheight = 20", f"width = {side}\nheight = {side + 1}"))
    assert "the limit is 4,000,000 cells" in refused(capsys, ["simulate", str(over)])


def item(command, params, jump_id):
    return {"type": "SimpleItem", "command": command, "frame": 3, "params": params, "autoContinue": True,
            "doJumpId": jump_id}


PLAN = {
    "fileType": "Plan", "version": 1, "groundStation": "QGroundControl",
    "mission": {"version": 2, "firmwareType": 10, "vehicleType": 10, "cruiseSpeed": 2.0,
                "plannedHomePosition": [59.9, 10.7, 0],
                "items": [item(16, [0, 0, 0, None, 59.901, 10.7, 0], 1), item(16, [0, 0, 0, None, 59.902, 10.701, 0], 2)]},
    "geoFence": {"version": 2, "polygons": [], "circles": []},
    "rallyPoints": {"version": 2, "points": []},
}


def circle(center, radius):
    return {"circle": {"center": center, "radius": radius}, "inclusion": False, "version": 1}


PLAN_EDITS = [
    ("jump with a null target", lambda d: d["mission"]["items"].append(item(177, [None, 2, 0, 0, 0, 0, 0], 3)),
     "item 3 (DO_JUMP)", "needs its target item (param1)"),
    ("fence circle of infinite radius", lambda d: d["geoFence"]["circles"].append(circle([59.9, 10.7], 1e400)),
     "geoFence.circles[0].circle.radius", "at most 2e+07 m, not inf"),
    ("fence polygon of numbers", lambda d: d["geoFence"]["polygons"].append(
        {"inclusion": False, "polygon": [1, 2, 3], "version": 1}), "geoFence.polygons[0].polygon[0]",
     "must be [latitude, longitude]"),
    ("polygons = 5", lambda d: d["geoFence"].update(polygons=5), "geoFence.polygons", "must be a list"),
    ("circles = 7", lambda d: d["geoFence"].update(circles=7), "geoFence.circles", "must be a list"),
    ("rally points [5]", lambda d: d["rallyPoints"].update(points=[5]), "rallyPoints.points[0]",
     "must be [latitude, longitude]"),
    ("NaN circle centre", lambda d: d["geoFence"]["circles"].append(circle([float("nan"), 10.7], 10.0)),
     "geoFence.circles[0].circle.center", "latitude nan"),
    ("cruise 1e300", lambda d: d["mission"].update(cruiseSpeed=1e300), "mission.cruiseSpeed", "at most 100 m/s"),
]


@pytest.mark.parametrize("what,edit,field,words", PLAN_EDITS, ids=[e[0] for e in PLAN_EDITS])
def test_a_bad_plan_is_refused_in_one_line(tmp_path, capsys, what, edit, field, words):
    data = copy.deepcopy(PLAN)
    edit(data)
    path = tmp_path / "bad.plan"
    path.write_text(json.dumps(data).replace("Infinity", "1e400"))   # JSON's own spelling of a too-large number
    line = refused(capsys, ["mission", str(path)])
    assert f"bad.plan: {field}: " in line and words in line, line


def test_the_good_plan_of_these_tests_is_read(tmp_path, capsys):
    path = tmp_path / "good.plan"
    path.write_text(json.dumps(PLAN))
    assert main(["mission", str(path)]) == 0


WPL_HEAD = "QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t59.9\t10.7\t0\t1\n1\t0\t3\t16\t0\t0\t0\t0\t59.91\t10.7\t0\t1\n"


@pytest.mark.parametrize("radius,words", [("inf", "param1 must be finite, not inf"),
                                          ("1e300", "must be positive and at most 2e+07 m, not 1e+300")])
def test_a_wpl_fence_circle_of_absurd_radius_is_refused(tmp_path, capsys, radius, words):
    path = tmp_path / "bad.waypoints"
    path.write_text(WPL_HEAD + f"2\t0\t3\t5004\t{radius}\t0\t0\t0\t59.9\t10.7\t0\t1\n")
    line = refused(capsys, ["mission", str(path)])
    assert "bad.waypoints: line 4: " in line and words in line, line


def test_a_candidate_ring_of_ten_million_headings_is_refused_with_one_line(tmp_path, capsys):
    """Issue 31: planner.n_headings = 1e7 was taken: 1 GB and 43 s a step."""
    from usv_guidance.cli import main

    bad = tmp_path / "ring.toml"
    bad.write_text('name = "ring"\n[grid]\ncell_size_m = 10.0\nwidth = 20\nheight = 20\n[planner]\n'
                   'n_headings = 10000000\n[[vessel]]\nname = "A"\nstart_m = [10.0, 10.0]\n'
                   'goal_m = [150.0, 150.0]\nspeed_mps = 2.0\n')
    assert main(["simulate", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{bad}: planner.n_headings: must be at most 360, not 10000000" in err, err
