"""QGroundControl missions: every file of ../shared/testdata/missions, round trips, fences, the global path."""

import itertools
import json
import math
import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from usv_guidance.cli import main
from usv_guidance.guidance import Guidance, Snapshot
from usv_guidance.kinematics import KinematicState, VesselLimits, step
from usv_guidance.messages import OwnShip
from usv_guidance.mission import Circle, Fences, Item, Mission, MissionError, load_mission, parse_wpl, save_plan
from usv_guidance.mission import commands as C
from usv_guidance.mission.chart import build_chart
from usv_guidance.mission.global_path import plan_global_path
from usv_guidance.planners import PlannerConfig, make_planner

ROOT = Path(__file__).resolve().parent.parent
TESTDATA = ROOT.parent / "shared" / "testdata" / "missions"
# in CI the shared test data must be there: a missing copy fails instead of skipping
needs_testdata = pytest.mark.skipif(not TESTDATA.exists() and not os.environ.get("CI"),
                                    reason="../shared/testdata is not beside the checkout")

# file -> (items after home, route points a boat sails, home?, inclusion polys, exclusion polys, warnings about)
LOADABLE = {
    "ardupilot_rover1.txt": (19, 16, True, 0, 0, []),
    "mavsdk_mission_planner_sample.txt": (4, 2, False, 0, 0, ["NAV_TAKEOFF", "no home"]),
    "mavsdk_qgroundcontrol_sample.plan": (6, 4, True, 0, 0, ["NAV_TAKEOFF", "IMAGE_START_CAPTURE"]),
    "mavsdk_qgroundcontrol_sample_with_digicam_control.plan": (1, 0, False, 0, 0, ["DO_DIGICAM_CONTROL"]),
    "mavsdk_qgroundcontrol_sample_with_survey.plan": (13, 8, True, 0, 0, ["survey", "DO_SET_CAM_TRIGG_DIST"]),
    "qgc_100Waypoints.waypoints.txt": (99, 97, True, 0, 0, ["NAV_TAKEOFF", "DO_SET_CAM_TRIGG_DIST"]),
    "qgc_ArduPilotSITL-ArduRover.plan": (8, 7, True, 0, 0, []),
    "qgc_SectionTest.plan": (5, 3, True, 0, 0, ["NAV_TAKEOFF", "DO_MOUNT_CONTROL"]),
    "qgc_ce_geofence_rd_2.plan": (0, 0, True, 1, 1, []),
    "qgc_simple_square.plan": (5, 4, True, 0, 0, ["NAV_TAKEOFF"]),
}
REFUSED = {
    "ardupilot_rover-test-rally.txt": "line 1: a MAVProxy rally file (RALLY lines), not a QGC WPL mission",
    "mavsdk_qgroundcontrol_sample_wrong_mission_version.plan": "mission.version: mission version 7 is not supported",
    "mavsdk_qgroundcontrol_sample_with_structured_scan.plan": "mission.items[1]: ComplexItem 'StructureScan' has no "
                                                               "pre-computed items",
}


@needs_testdata
def test_every_shared_mission_file_is_covered():
    assert {p.name for p in TESTDATA.iterdir()} == set(LOADABLE) | set(REFUSED)


@needs_testdata
@pytest.mark.parametrize("name", sorted(LOADABLE))
def test_loads_with_the_right_items_fences_and_warnings(name):
    n_items, n_route, has_home, n_in, n_out, warn_words = LOADABLE[name]
    m = load_mission(TESTDATA / name)
    route, route_warnings = m.route()
    assert len(m.items) == n_items
    assert len(route) == n_route
    assert (m.home is not None) == has_home
    assert (len(m.fences.inclusion_polygons), len(m.fences.exclusion_polygons)) == (n_in, n_out)
    text = " ".join(m.warnings + route_warnings)
    for word in warn_words:
        assert word in text
    for w in m.warnings + route_warnings:
        assert "\n" not in w


@needs_testdata
def test_ardurover_commands_mean_what_a_boat_does():
    m = load_mission(TESTDATA / "qgc_ArduPilotSITL-ArduRover.plan")
    route, _ = m.route()
    assert [p.speed_mps for p in route] == [15.0, 15.0, 5.0, 5.0, 5.0, 5.0, 5.0]   # DO_CHANGE_SPEED [1, 5, -1]
    assert route[2].hold_s == 20.0                                                  # LOITER_TIME 20 s
    assert math.isinf(route[-1].hold_s) and route[-1].label.startswith("home")      # RTL
    assert (route[-1].lat_deg, route[-1].lon_deg) == m.home[:2]
    assert m.items[1].frame == 0 and m.items[0].frame == 3                          # frames as written


@needs_testdata
def test_rover1_speeds_follow_do_change_speed():
    route, _ = load_mission(TESTDATA / "ardupilot_rover1.txt").route()
    # rows 1, 5 and 11 are DO_CHANGE_SPEED 5, 1 and 5 m/s
    assert [p.speed_mps for p in route] == [5.0] * 3 + [1.0] * 5 + [5.0] * 8


@needs_testdata
@pytest.mark.parametrize("name", sorted(REFUSED))
def test_refused_with_one_clear_line(name, capsys):
    with pytest.raises(MissionError) as err:
        load_mission(TESTDATA / name)
    assert REFUSED[name] in str(err.value) and str(err.value).startswith(str(TESTDATA / name))
    assert main(["mission", str(TESTDATA / name)]) == 2
    out = capsys.readouterr().err
    assert out.count("\n") == 1 and REFUSED[name] in out


@needs_testdata
@pytest.mark.parametrize("name", sorted(LOADABLE))
def test_round_trip_load_save_load_is_identical(name, tmp_path):
    m = load_mission(TESTDATA / name)
    out = save_plan(m, tmp_path / "again.plan")
    again = load_mission(out)
    assert m.same_as(again)
    twice = load_mission(save_plan(again, tmp_path / "twice.plan"))
    assert (tmp_path / "again.plan").read_text() == (tmp_path / "twice.plan").read_text()
    assert twice.same_as(m)
    data = json.loads(out.read_text())  # what QGroundControl expects to find
    assert data["fileType"] == "Plan" and data["mission"]["version"] == 2
    assert all(len(i["params"]) == 7 and i["type"] == "SimpleItem" for i in data["mission"]["items"])


def test_do_jump_repeats_as_written_and_is_bounded():
    wp = [Item(C.NAV_WAYPOINT, lat_deg=59.9 + k * 1e-3, lon_deg=10.7, jump_id=k + 1) for k in range(2)]
    m = Mission("t", (59.9, 10.7, 0.0), [*wp, Item(C.DO_JUMP, params=(1, 2, 0, 0), jump_id=3)])
    route, warnings = m.route()
    assert len(route) == 2 * 3 and not warnings
    forever = Mission("t", (59.9, 10.7, 0.0), [*wp, Item(C.DO_JUMP, params=(1, -1, 0, 0), jump_id=3)])
    route, warnings = forever.route(max_repeats=4)
    assert len(route) == 2 * 5 and "bounded to 4" in warnings[0]


GOOD_PLAN = {
    "fileType": "Plan", "version": 1, "groundStation": "x",
    "mission": {"version": 2, "cruiseSpeed": 3, "plannedHomePosition": [59.9, 10.7, 0],
                "items": [{"type": "SimpleItem", "command": 16, "frame": 3, "autoContinue": True, "doJumpId": 1,
                           "params": [0, 0, 0, None, 59.905, 10.7, 0]}]},
    "geoFence": {"version": 2, "polygons": [], "circles": []},
    "rallyPoints": {"version": 2, "points": []},
}


@pytest.mark.parametrize("edit, words", [
    (lambda t: "this is not json", "not JSON"),
    (lambda t: "", "the file is empty"),
    (lambda t: t.replace('"Plan"', '"Mission"'), "fileType: fileType must be \"Plan\""),
    (lambda t: t.replace('"items"', '"itemz"'), "mission.items: is missing or not a list"),
    (lambda t: t.replace("59.905", "95.0"), "mission.items[0].params: latitude 95.0 is not in [-90, 90]"),
    (lambda t: t.replace("59.905", "NaN"), "mission.items[0].params: latitude nan is not in [-90, 90]"),
], ids=["not-json", "empty", "file-type", "no-items", "lat-95", "nan"])
def test_bad_plan_files_exit_2_with_one_line(tmp_path, capsys, edit, words):
    p = tmp_path / "bad.plan"
    p.write_text(edit(json.dumps(GOOD_PLAN)))
    assert main(["mission", str(p)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(p) in err and words in err


def test_waypoint_inside_an_exclusion_zone_is_an_error_naming_it(tmp_path, capsys):
    plan = json.loads(json.dumps(GOOD_PLAN))
    plan["geoFence"]["circles"] = [{"circle": {"center": [59.905, 10.7], "radius": 100}, "inclusion": False,
                                    "version": 1}]
    p = tmp_path / "rock.plan"
    p.write_text(json.dumps(plan))
    assert main(["mission", str(p)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "item 1 (NAV_WAYPOINT): lies inside an exclusion zone" in err


def test_bad_wpl_lines_are_named(tmp_path):
    p = tmp_path / "bad.txt"
    p.write_text("QGC WPL 110\n0\t1\t0\t16\t0\t0\t0\t0\t59.9\t10.7\t0\t1\n1\t0\t3\t16\t0\t0\t0\t0\tabc\t10.7\t0\t1\n")
    with pytest.raises(MissionError, match="line 3: latitude 'abc' is not a number"):
        load_mission(p)
    p.write_text("QGC WPL 110\r\n0\t1\t0\t16\t0\t0\t0\t0\t59.9\t10.7\t0\r\n")
    with pytest.raises(MissionError, match="line 2: needs 12 fields, has 11"):
        load_mission(p)


def test_wpl_fence_rows_become_fences(tmp_path):
    rows = ["QGC WPL 110", "0\t1\t0\t16\t0\t0\t0\t0\t59.9\t10.7\t0\t1"]
    square = [(59.901, 10.701), (59.901, 10.703), (59.903, 10.703), (59.903, 10.701)]
    rows += [f"{k + 1}\t0\t0\t5002\t4\t0\t0\t0\t{a}\t{b}\t0\t1" for k, (a, b) in enumerate(square)]
    rows += ["5\t0\t0\t5004\t30\t0\t0\t0\t59.905\t10.705\t0\t1", "6\t0\t3\t16\t0\t0\t0\t0\t59.91\t10.7\t0\t1"]
    p = tmp_path / "fence.waypoints"
    p.write_text("\n".join(rows))  # no final newline
    m = load_mission(p)
    assert m.fences.exclusion_polygons == (tuple(square),)
    assert m.fences.exclusion_circles == (Circle(59.905, 10.705, 30.0),)
    assert len(m.route()[0]) == 1


def mission_with(fences: Fences, wps=((59.9045, 10.7), (59.9045, 10.708))) -> Mission:
    items = [Item(C.NAV_WAYPOINT, lat_deg=a, lon_deg=b, jump_id=k + 1) for k, (a, b) in enumerate(wps)]
    return Mission("t", (59.9, 10.7, 0.0), items, 3.0, fences)


def test_fence_rasterisation_points_inside_are_occupied():
    rock = Circle(59.902, 10.704, 60.0)
    island = ((59.9030, 10.7070), (59.9030, 10.7090), (59.9040, 10.7090), (59.9040, 10.7070))
    pen = ((59.8990, 10.6980), (59.8990, 10.7120), (59.9070, 10.7120), (59.9070, 10.6980))
    chart = build_chart(mission_with(Fences((pen,), (island,), (), (rock,))), margin_m=0.0, cell_size_m=5.0)
    f = chart.frame
    raw = chart.raw
    assert raw.is_occupied(*f.geodetic2enu(59.902, 10.704))              # centre of the rock
    assert raw.is_occupied(*f.geodetic2enu(59.9035, 10.708))             # inside the island
    assert raw.is_occupied(*f.geodetic2enu(59.9073, 10.7000))            # outside the inclusion pen
    assert not raw.is_occupied(*f.geodetic2enu(59.9005, 10.7000))        # open water in the pen
    e, n = f.geodetic2enu(59.902, 10.704)
    assert not raw.is_occupied(e + 75.0, n)                              # just clear of the rock
    inflated = build_chart(mission_with(Fences((), (), (), (rock,))), margin_m=30.0, cell_size_m=5.0)
    e, n = inflated.frame.geodetic2enu(59.902, 10.704)
    assert inflated.grid.is_occupied(e + 85.0, n) and not inflated.grid.is_occupied(e + 100.0, n)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**32 - 1))
@example(3940179)   # a thin triangle whose edge clips a cell corner between the old edge samples
def test_random_exclusion_polygons_cover_their_inside(seed):
    rng = np.random.default_rng(seed)
    k = int(rng.integers(3, 9))
    ang = np.sort(rng.uniform(0, 2 * np.pi, k))
    rad = rng.uniform(30, 150, k)
    ce, cn = rng.uniform(-200, 200, 2)
    from usv_guidance.geo import LocalFrame

    frame = LocalFrame(59.9, 10.7)
    verts = [frame.enu2geodetic(ce + r * np.sin(a), cn + r * np.cos(a)) for a, r in zip(ang, rad)]
    chart = build_chart(mission_with(Fences((), (tuple(verts),)), wps=((59.9, 10.7),)), margin_m=0.0, cell_size_m=5.0)
    from matplotlib.path import Path as MplPath

    poly_m = np.array([chart.frame.geodetic2enu(a, b) for a, b in verts])
    pts = rng.uniform(poly_m.min(axis=0), poly_m.max(axis=0), (200, 2))
    inside = MplPath(poly_m).contains_points(pts)
    occupied = chart.raw.is_occupied(pts[:, 0], pts[:, 1])
    assert np.all(occupied[inside])                   # every point inside the fence is in an occupied cell
    far = np.array([np.min(np.hypot(*(poly_m - p).T)) for p in pts])  # crude distance to the vertices
    assert not np.any(occupied[~inside & (far > 400)])


def sail(chart, path, speed=3.0, max_s=2000.0):
    cfg = PlannerConfig(limits=VesselLimits(20.0, 0.5))
    planner = make_planner("lsda-apf", chart.grid, cfg)
    g = Guidance(planner, path.points_m, speed)
    s = KinematicState(0.0, 0.0, 0.0, 0.0)
    track = [(0.0, 0.0)]
    t = 0.0
    while t < max_s and not g.finished:
        sp = g.step(Snapshot(OwnShip(s.east_m, s.north_m, s.heading_deg, s.speed_mps, t)))
        if sp.mode == "arrived":
            break
        s = step(s, sp.heading_deg, sp.speed_mps, 1.0, cfg.limits)
        track.append((s.east_m, s.north_m))
        t += 1.0
    return g, track


def test_global_path_avoids_fences_and_lsda_apf_sails_the_harbour_mission():
    m = load_mission(ROOT / "mission_files" / "harbour.plan")
    chart = build_chart(m, margin_m=20.0)
    path = plan_global_path(chart)
    for leg in path.legs_m:
        for a, b in zip(leg, leg[1:]):
            assert chart.grid.segment_free(a, b)      # A* never crosses a fence or its margin
    pts = [chart.home_m, *path.points_m]
    for a, b in zip(pts, pts[1:]):
        assert chart.grid.segment_free(a, b)          # nor do the simplified legs
    assert len(path.points_m) <= 8
    g, track = sail(chart, path)
    assert g.finished
    last = chart.route_m[-1]
    assert math.hypot(track[-1][0] - last[0], track[-1][1] - last[1]) <= chart.grid.cell_size_m
    for a, b in zip(track, track[1:]):
        assert chart.raw.segment_free(a, b)            # never aground on a breakwater or an islet


def test_mission_cli_summary_json_and_plot(tmp_path, capsys):
    plan = ROOT / "mission_files" / "harbour.plan"
    assert main(["mission", str(plan), "--margin-m", "20", "--plot", str(tmp_path / "m.png"),
                 "--save", str(tmp_path / "copy.plan")]) == 0
    out = capsys.readouterr().out
    assert "3 waypoints" in out and "2 exclusion polygons" in out and "2 exclusion circles" in out
    assert (tmp_path / "m.png").read_bytes()[:4] == b"\x89PNG"
    assert load_mission(tmp_path / "copy.plan").same_as(load_mission(plan))
    assert main(["mission", str(plan), "--json", "--margin-m", "20"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) >= {"home", "waypoints", "fences", "warnings"}
    assert set(data["home"]) == {"lat", "lon"}
    assert all({"lat", "lon", "speed_mps"} <= set(w) for w in data["waypoints"])
    assert set(data["fences"]) >= {"inclusion_polygons", "exclusion_polygons", "exclusion_circles"}
    assert all({"lat", "lon", "radius_m"} == set(c) for c in data["fences"]["exclusion_circles"])
    assert data["path_length_m"] >= data["straight_length_m"] > 1000


@pytest.mark.parametrize("name", ["local_optimum", "head_on", "crossing", "overtaking", "static_obstacles"])
def test_paper_scenarios_ship_as_georeferenced_plans(name):
    m = load_mission(ROOT / "mission_files" / f"paper_{name}.plan")
    assert m.home is not None and len(m.route()[0]) >= 1
    assert len(m.fences.exclusion_polygons) > 0


@pytest.mark.parametrize("name", ["local_optimum", "head_on", "crossing", "overtaking", "static_obstacles"])
def test_a_point_too_near_a_fence_is_refused_with_its_distance_and_a_margin_that_keeps_it(name, capsys):
    """Issue 30: every paper_*.plan failed `usv-guidance mission` with the default 50 m margin
    ("lies within 50 m of a fence"), and nothing said what margin would do: the paper's
    scenarios are tens of metres across. The refusal now says how far the point is and a
    margin that keeps it, and that margin is accepted."""
    import re

    from usv_guidance.cli import main

    path = ROOT / "mission_files" / f"paper_{name}.plan"
    assert main(["mission", str(path)]) == 2
    (err,) = capsys.readouterr().err.strip().splitlines()
    found = re.fullmatch(rf"usv-guidance: error: {re.escape(str(path))}: item 2 \(NAV_WAYPOINT\): lies ([0-9.]+) m from "
                         r"a fence, within the 50 m margin kept from fences; move it, or give a margin of ([0-9.]+) m "
                         r"or less", err)
    assert found, err
    away_m, fits_m = float(found.group(1)), float(found.group(2))
    assert 0 < fits_m < away_m < 50
    assert main(["mission", str(path), "--margin-m", str(fits_m)]) == 0


ROVER_WPL = """QGC WPL 110
0\t1\t0\t16\t0\t0\t0\t0\t59.900000\t10.700000\t0\t1
1\t0\t3\t22\t0\t0\t0\t0\t59.900500\t10.700000\t10\t1
2\t0\t3\t16\t0\t0\t0\t0\t59.901000\t10.700000\t0\t1
3\t0\t3\t16\t0\t0\t0\t0\t59.901000\t10.702000\t0\t1
4\t0\t3\t177\t2\t{repeat}\t0\t0\t0\t0\t0\t1
5\t0\t3\t178\t1\t1.5\t-1\t0\t0\t0\t0\t1
6\t0\t3\t18\t2\t0\t15\t0\t59.902000\t10.702000\t0\t1
7\t0\t3\t16\t0\t3\t0\t0\t59.902000\t10.700000\t0\t1
8\t0\t3\t21\t0\t0\t0\t0\t59.902500\t10.700000\t0\t1
"""


@pytest.mark.parametrize("repeat", [2, -1])
def test_one_reading_of_a_rover_mission_file_and_of_the_same_mission_downloaded(tmp_path, repeat):
    """NAV_TAKEOFF and NAV_LAND are skipped (Rover skips them); DO_JUMP to item 2 repeats the
    square twice (or for ever: bounded, and said); LOITER_TURNS is finite (2 turns of 15 m at
    1.5 m/s); DO_CHANGE_SPEED after the jump applies from there; the daemon reads the
    autopilot's downloaded items into the very same route."""
    from usv_guidance.daemon.mission_client import MissionItem, mission_from_items

    path = tmp_path / "rover.waypoints"
    path.write_text(ROVER_WPL.format(repeat=repeat))
    m = load_mission(path)
    route, warnings = m.route(2.0, max_repeats=4)
    passes = 1 + (2 if repeat == 2 else 4)
    assert [round(p.lon_deg, 6) for p in route[:2 * passes]] == [10.7, 10.702] * passes
    tail = route[2 * passes:]
    assert [(p.speed_mps, p.acceptance_m) for p in tail] == [(1.5, None), (1.5, 3.0)]
    assert tail[0].hold_s == pytest.approx(2 * 2 * math.pi * 15.0 / 1.5)          # finite: the route goes on
    assert any("NAV_TAKEOFF" in w for w in m.warnings) and any("NAV_LAND" in w for w in m.warnings)
    assert ("for ever" in " ".join(warnings)) == (repeat == -1)
    # as the SITL stores it after an upload, and the daemon downloads it
    rows = [line.split("\t") for line in ROVER_WPL.format(repeat=repeat).splitlines()[1:]]
    items = [MissionItem(int(r[0]), int(r[2]), int(r[3]), *map(float, r[4:8]), float(r[8]), float(r[9]), float(r[10]))
             for r in rows]
    spec, _ = mission_from_items(items, 2.0)
    if repeat == 2:   # the daemon's default bound (10) is past a repeat of 2: the same route exactly
        assert spec.waypoints_deg == tuple((p.lat_deg, p.lon_deg) for p in route)
        assert spec.speeds_mps == tuple(p.speed_mps for p in route)
        assert spec.holds_s == tuple(p.hold_s for p in route)
        assert spec.acceptances_m == tuple(p.acceptance_m for p in route) and spec.acceptances_m[-1] == 3.0


@pytest.mark.parametrize("repeat", [2, -1])
def test_the_sitl_auto_sails_the_route_the_mission_report_prints(repeat):
    """The SITL's AUTO reads the uploaded items with the same interpreter: it reaches the route's
    points in the route's order (item sequence numbers, jumps and all), holds the finite
    LOITER_TURNS, takes DO_CHANGE_SPEED after the jump, and ends the repeat-2 mission ("Mission
    complete"); the repeat -1 mission loops past the report's bound, as Rover's AUTO does."""
    from mavhelpers import FRAME, GCS, wire

    from sitl_bridge.autopilot import Autopilot
    from usv_guidance.link.mav import encoder, mavlink
    from usv_guidance.kinematics import VesselLimits

    text = ROVER_WPL.format(repeat=repeat)
    m = parse_wpl(text, "rover.waypoints")
    route, _ = m.route(2.0, max_repeats=4)
    # what AUTO meets: the same reading, unbounded (for repeat -1, round and round)
    expected = route if repeat == 2 else list(itertools.islice(m.legs(2.0, max_repeats=None), len(route) + 4))
    ap = Autopilot(FRAME, (0.0, 0.0), 0.0, 2.0, VesselLimits(90.0, 1.0), encoder(1, 1))

    def send(msg, t=0.0):
        return [m for _, m in ap.handle(wire(msg, GCS), 0, t)]

    rows = [line.split("\t") for line in text.splitlines()[1:]]
    send(GCS.mission_count_encode(1, 1, len(rows), 0))
    for r in rows:
        send(GCS.mission_item_int_encode(1, 1, int(r[0]), int(r[2]), int(r[3]), 0, 1, *map(float, r[4:8]),
                                         int(round(float(r[8]) * 1e7)), int(round(float(r[9]) * 1e7)), float(r[10])))
    assert len(ap.mission) == len(rows)
    send(GCS.command_long_encode(1, 1, mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0))
    send(GCS.command_long_encode(1, 1, mavlink.MAV_CMD_MISSION_START, 0, 0, 0, 0, 0, 0, 0, 0))
    t, dt, reached = 0.0, 0.2, []
    while t < 3000.0 and len(reached) < len(expected):
        for _, msg in ap.step(t, dt):
            if msg.get_type() == "MISSION_ITEM_REACHED":
                reached.append(msg.seq)
                p = expected[len(reached) - 1]   # each point within its acceptance radius (param2, else WP_RADIUS)
                e, n = FRAME.geodetic2enu(p.lat_deg, p.lon_deg)
                assert math.hypot(ap.state.east_m - e, ap.state.north_m - n) <= (p.acceptance_m or ap.params["WP_RADIUS"])
        if repeat == 2 and any("Mission complete" in x for _, x in ap.statustexts):
            break
        t += dt
    if repeat == 2:
        assert reached == [p.seq for p in route]
        assert any("Mission complete" in x for _, x in ap.statustexts)
        assert ap.cruise_speed_mps == pytest.approx(1.5)
        loiter = [p for p in route if "LOITER_TURNS" in p.label][0]
        assert t >= loiter.hold_s   # the loiter was held, and the mission went on past it
    else:   # past the report's bound of 4 repeats, and still going round
        assert reached == [p.seq for p in expected] and reached[:len(route) - 2] == [p.seq for p in route[:-2]]
        assert reached[len(route) - 2:] == [2, 3] * 3   # items 2 and 3 (item 1 is the NAV_TAKEOFF)
        assert not any("Mission complete" in x for _, x in ap.statustexts)


def test_the_daemon_downloads_the_rover_mission_and_sails_the_route_the_report_prints():
    """The daemon (in process, against the SITL's state machine, every message through the
    wire format) downloads the repeat-2 mission, reads it with the one interpreter, and sails
    it to its end: each point of ``usv-guidance mission``'s route is reached in order, the
    finite loiter is held, and the mission completes."""
    from mavhelpers import FRAME, GCS, wire

    from sitl_bridge.autopilot import Autopilot
    from usv_guidance.daemon.core import DaemonConfig, GuidanceDaemon
    from usv_guidance.link.mav import encoder

    text = ROVER_WPL.format(repeat=2)
    route, _ = parse_wpl(text, "rover.waypoints").route(2.0)
    ap = Autopilot(FRAME, (0.0, 0.0), 0.0, 2.0, VesselLimits(30.0, 0.5), encoder(1, 1))
    rows = [line.split("\t") for line in text.splitlines()[1:]]
    ap.handle(wire(GCS.mission_count_encode(1, 1, len(rows), 0), GCS), 0, 0.0)
    for r in rows:
        ap.handle(wire(GCS.mission_item_int_encode(1, 1, int(r[0]), int(r[2]), int(r[3]), 0, 1, *map(float, r[4:8]),
                                                   int(round(float(r[8]) * 1e7)), int(round(float(r[9]) * 1e7)),
                                                   float(r[10])), GCS), 0, 0.0)
    d = GuidanceDaemon(DaemonConfig.of(arm=True, safe_distance_m=20.0, open_water=True))
    t, dt, reached, index = 0.0, 0.1, [], 0
    while t < 1500.0 and not d.finished:
        for _, m in ap.step(t, dt) + ap.telemetry(t):
            d.on_message(wire(m), 0, t)
        for _, m in d.tick(t):
            for _, reply in ap.handle(wire(m, d.mav), 0, t):
                d.on_message(wire(reply), 0, t)
        if d.guidance is not None and d.guidance.index != index:
            reached.append((ap.state.east_m, ap.state.north_m))
            index = d.guidance.index
        t += dt
    assert d.finished and len(d.mission.waypoints_deg) == len(route)
    assert len(reached) == len(route)
    for (e, n), p in zip(reached, route):   # within WP_RADIUS (2 m) or the point's own param2 (3 m)
        pe, pn = FRAME.geodetic2enu(p.lat_deg, p.lon_deg)
        assert math.hypot(e - pe, n - pn) <= (p.acceptance_m or 2.0) + 0.5, (p.label, e - pe, n - pn)
    loiter = next(p for p in route if "LOITER_TURNS" in p.label)
    assert t >= loiter.hold_s
