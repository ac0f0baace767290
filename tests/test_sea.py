"""The imperfect world: the AIS channel, the [sea] table, the simulator's sea and the suites'."""

import math
from pathlib import Path

import numpy as np
import pytest

from usv_guidance.errors import ScenarioError
from usv_guidance.eval.imazu import imazu_scenarios
from usv_guidance.eval.random_suite import random_scenarios
from usv_guidance.eval.scales import SCALES
from usv_guidance.eval.sea_suite import nearest_scale, with_sea
from usv_guidance.scenario import parse_scenario
from usv_guidance.sea.ais_channel import AisChannel, class_a_interval_s, class_b_interval_s
from usv_guidance.sea.spec import SeaSpec
from usv_guidance.sim.world import simulate
from usv_guidance.tracking import Report
from usv_guidance.units import KNOT_MPS


def test_reporting_intervals_are_itu_r_m1371_tables_1_and_2():
    kn = KNOT_MPS
    assert class_a_interval_s(2.0 * kn, False, moored=True) == 180.0   # at anchor or moored
    assert class_a_interval_s(4.0 * kn, False, moored=True) == 10.0
    assert class_a_interval_s(1.0 * kn, False) == 10.0         # slow but under way (issue 29's 0-14 kn)
    assert class_a_interval_s(10.0 * kn, False) == 10.0
    assert class_a_interval_s(10.0 * kn, True) == pytest.approx(10.0 / 3.0)
    assert class_a_interval_s(20.0 * kn, False) == 6.0
    assert class_a_interval_s(20.0 * kn, True) == 2.0
    assert class_a_interval_s(30.0 * kn, False) == 2.0
    assert class_b_interval_s(1.0 * kn) == 180.0
    assert class_b_interval_s(8.0 * kn) == 30.0


def _straight_truths(t_s, speed_mps=5.0):
    return [Report("T", t_s, 0.0, speed_mps * t_s, 0.0, speed_mps, 257000001, rot_deg_s=0.0),
            Report("OWN", t_s, 0.0, -1000.0, 0.0, 1.0, rot_deg_s=0.0)]


def test_a_perfect_channel_reports_the_truth_at_its_fix_time_on_class_a_intervals():
    spec = SeaSpec(ais_class_b_fraction=0.0, ais_position_sigma_m=0.0, ais_cog_sigma_deg=0.0, ais_sog_sigma_mps=0.0,
                   ais_loss_fraction=0.0, ais_latency_min_s=2.0, ais_latency_max_s=2.0)
    ch = AisChannel(spec, np.random.default_rng(1), ["T", "OWN"], ["OWN"])
    got = []
    for k in range(0, 301):
        ch.transmit(float(k), _straight_truths(float(k)))
        got += ch.deliver("OWN", float(k))
    first, rest = got[0], got[1:]
    assert first.t_s <= 0.0 and first.north_m == pytest.approx(5.0 * first.t_s)   # made before the start
    fixes = [r.t_s for r in rest]
    assert np.allclose(np.diff(fixes), 10.0)                   # 9.7 kn: Class A, every 10 s
    assert all(r.north_m == pytest.approx(5.0 * r.t_s) and r.sog_mps == 5.0 and r.rot_deg_s == 0.0 for r in rest)
    assert 0.0 < fixes[0] <= 10.0                               # the first after the start: one interval on
    assert fixes[-1] + 2.0 <= 300.0 < fixes[-1] + 10.0 + 2.0    # each arrives 2 s after its fix, none lost


def test_noise_loss_and_latency_are_as_the_spec_says():
    spec = SeaSpec(ais_class_b_fraction=0.0, ais_position_sigma_m=10.0, ais_loss_fraction=0.2)
    ch = AisChannel(spec, np.random.default_rng(5), ["T", "OWN"], ["OWN"])
    got, arrivals = [], []
    for k in range(0, 20001):
        ch.transmit(float(k), _straight_truths(float(k)))
        new = ch.deliver("OWN", float(k))
        got += new
        arrivals += [k - r.t_s for r in new[1 if k == 0 else 0:]]
    err = np.array([r.north_m - 5.0 * r.t_s for r in got[1:]])
    assert 9.0 < err.std() < 11.0
    assert 0.17 < ch.lost / ch.sent < 0.23
    assert min(arrivals) >= 1.0 and max(arrivals) < 4.0       # 1-3 s late, seen at the next whole second


def test_class_b_ships_report_every_30_s():
    spec = SeaSpec(ais_class_b_fraction=1.0, ais_loss_fraction=0.0)
    ch = AisChannel(spec, np.random.default_rng(2), ["T", "OWN"], ["OWN"])
    got = []
    for k in range(0, 301):
        ch.transmit(float(k), _straight_truths(float(k)))
        got += ch.deliver("OWN", float(k))
    assert np.allclose(np.diff([r.t_s for r in got[1:]]), 30.0)
    assert all(r.rot_deg_s is None for r in got)             # Class B sends no rate of turn


SCENARIO = {
    "name": "sea-head-on", "dt_s": 1.0, "max_time_s": 400.0, "safe_distance_m": 30.0, "collision_distance_m": 6.0,
    "grid": {"cell_size_m": 5.0, "width": 160, "height": 160, "origin_m": [-400.0, -400.0]},
    "vessel": [
        {"name": "OWN", "start_m": [0.0, -300.0], "goal_m": [0.0, 300.0], "speed_mps": 2.0, "heading_deg": 0.0,
         "max_turn_rate_deg_s": 15.0, "max_accel_mps2": 0.5},
        {"name": "T1", "start_m": [5.0, 300.0], "heading_deg": 180.0, "speed_mps": 2.0, "guidance": "straight",
         "mmsi": 257000001},
    ],
}


def _with(sea=None, **vessel0):
    import copy

    data = copy.deepcopy(SCENARIO)
    data["vessel"][0].update(vessel0)
    if sea is not None:
        data["sea"] = sea
    return parse_scenario(data)


@pytest.mark.parametrize("edit, field, words", [
    ({"ais_loss_fraction": 1.5}, "sea.ais_loss_fraction", "at most 1"),
    ({"turn_rate_factor": 0.0}, "sea.turn_rate_factor", "positive"),
    ({"gnss_sigma": 1.0}, "sea", "gnss_sigma"),
    ({"ais_latency_min_s": 3.0, "ais_latency_max_s": 1.0}, "sea.ais_latency_max_s", "at least ais_latency_min_s"),
    ({"seed": 1.5}, "sea.seed", "whole number"),
])
def test_a_bad_sea_table_names_its_field(edit, field, words):
    with pytest.raises(ScenarioError) as err:
        _with(sea=edit)
    assert field in str(err.value) and words in str(err.value)


def test_she_sees_the_target_only_through_her_tracker_and_still_passes_clear():
    scn = _with(sea={"seed": 3, "ais_position_sigma_m": 3.0})
    result = simulate(scn)
    own = result.vessel("OWN")
    assert own.arrived and not own.collided
    assert result.min_separation_m > 30.0
    starts = [e for e in own.encounters if e["event"] == "start"]
    assert starts and starts[0]["other"] == "T1" and starts[0]["type"] == "head-on"
    again = simulate(scn)                                      # the same seed, the same sea
    assert again.to_json() == result.to_json()
    other = simulate(_with(sea={"seed": 4, "ais_position_sigma_m": 3.0}))
    assert other.to_json()["vessels"][0]["track"] != result.to_json()["vessels"][0]["track"]


def test_the_real_hull_turns_slower_than_her_model_and_the_current_carries_her():
    slow = simulate(_with(sea={"seed": 1, "turn_rate_factor": 0.5, "current_mps": 0.4, "current_toward_deg": 90.0,
                               "gnss_sigma_m": 0.0}))
    own = slow.vessel("OWN")
    turns = [abs((b[3] - a[3] + 180.0) % 360.0 - 180.0) for a, b in zip(own.track, own.track[1:])]
    assert max(turns) <= 0.5 * 15.0 + 1e-9 and max(turns) > 0.0
    # the current sets her east: over ground she moves more east than her heading alone takes her
    (_, e0, _, _, _), (_, e1, _, h1, v1) = own.track[0], own.track[1]
    assert e1 - e0 == pytest.approx(v1 * math.sin(math.radians(h1)) + 0.4)


def test_a_scripted_ship_steers_for_her_waypoints_and_one_stops():
    import copy

    data = copy.deepcopy(SCENARIO)
    data["vessel"][1].update(waypoints_m=[[5.0, 200.0]], goal_m=[200.0, 200.0], max_turn_rate_deg_s=15.0)
    data["vessel"].append({"name": "T2", "start_m": [-200.0, 100.0], "heading_deg": 90.0, "speed_mps": 1.0,
                           "guidance": "straight", "stop_at_s": 20.0})
    result = simulate(parse_scenario(data))
    t1, t2 = result.vessel("T1"), result.vessel("T2")
    assert any(abs(row[3] - 90.0) < 1.0 for row in t1.track)          # turned east at her waypoint
    assert t1.arrived
    after = [row for row in t2.track if row[0] >= 25.0]
    assert after and all(row[4] == 0.0 for row in after)             # stopped dead


def test_a_scripted_turn_whose_point_falls_between_steps_is_one_turn_not_a_circle():
    """At model scale (1 m cells: half a cell is 0.5 m) a ship at 1.21 m/s scripted to turn 40 deg
    to port at a point 10.3 m ahead comes no nearer than 0.59 m of it at any 1 s step: she is
    there once it lies abaft her beam within one step's run, and turns 40 deg once. Before, she
    steered back for the point and circled it (model random-1-0018 at sea)."""
    turn = math.radians(-40.0)
    point = (0.0, 10.3)
    far = (point[0] + 100.0 * math.sin(turn), point[1] + 100.0 * math.cos(turn))
    data = {
        "name": "scripted-turn-between-steps", "dt_s": 1.0, "max_time_s": 30.0, "safe_distance_m": 3.0,
        "collision_distance_m": 0.6,
        "grid": {"cell_size_m": 1.0, "width": 200, "height": 200, "origin_m": [-100.0, -60.0]},
        "vessel": [
            {"name": "OWN", "start_m": [60.0, -50.0], "goal_m": [60.0, -20.0], "speed_mps": 1.0, "heading_deg": 0.0,
             "max_turn_rate_deg_s": 90.0, "max_accel_mps2": 1.0},
            {"name": "T", "start_m": [0.0, 0.0], "heading_deg": 0.0, "speed_mps": 1.21, "guidance": "straight",
             "waypoints_m": [list(point)], "goal_m": list(far), "max_turn_rate_deg_s": 90.0, "max_accel_mps2": 1.0},
        ]}
    track = simulate(parse_scenario(data)).vessel("T").track
    assert min(math.hypot(r[1] - point[0], r[2] - point[1]) for r in track) > 0.5    # never within half a cell
    turned = sum(abs((b[3] - a[3] + 180.0) % 360.0 - 180.0) for a, b in zip(track, track[1:]))
    assert turned == pytest.approx(40.0, abs=1.0)
    assert track[-1][3] == pytest.approx(320.0, abs=0.5) and track[-1][4] == pytest.approx(1.21)


def test_stop_at_s_is_for_scripted_ships_only():
    with pytest.raises(ScenarioError, match=r"vessel\[0\].stop_at_s: is for a straight"):
        _with(stop_at_s=10.0)


def test_with_sea_keeps_the_suite_and_draws_its_own_manoeuvres():
    specs = random_scenarios(20, seed=3, scale=SCALES["usv"])
    before = repr(specs)
    a = with_sea(specs, SCALES["usv"], 7)
    assert repr(specs) == before                                     # the suite itself untouched
    assert repr(a) == repr(with_sea(specs, SCALES["usv"], 7))        # reproducible
    assert repr(a) != repr(with_sea(specs, SCALES["usv"], 8))
    assert all(s["sea"]["seed"] == 7 + k for k, s in enumerate(a))
    scripted = [v for s in a for v in s["vessel"] if "waypoints_m" in v or "stop_at_s" in v]
    assert scripted                                                  # some targets manoeuvre
    for s in a:
        parse_scenario(s)                                            # every one a valid scenario


def test_the_model_scale_sea_is_the_usv_sea_made_small():
    usv = with_sea(imazu_scenarios(SCALES["usv"])[:1], SCALES["usv"], 1)[0]["sea"]
    model = with_sea(imazu_scenarios(SCALES["model"])[:1], SCALES["model"], 1)[0]["sea"]
    k_d = SCALES["model"].nm_m / SCALES["usv"].nm_m
    assert model["ais_position_sigma_m"] == pytest.approx(usv["ais_position_sigma_m"] * k_d)
    assert model["ais_time_factor"] < 1.0 and usv["ais_time_factor"] == 1.0
    # a report as often per "NM" sailed: each usv vessel's interval (Class A and B, steady and
    # turning) is the model's standing for her, made as much shorter as the model's time runs
    k_t = model["ais_time_factor"]
    k_v = k_d / k_t                  # model speed per usv speed
    assert model["ais_speed_factor"] == pytest.approx(1.0 / k_v) and usv["ais_speed_factor"] == 1.0
    for fraction_b in (0.0, 1.0):
        at_usv = AisChannel(SeaSpec(**{**usv, "ais_class_b_fraction": fraction_b}), np.random.default_rng(1), ["T"], [])
        at_model = AisChannel(SeaSpec(**{**model, "ais_class_b_fraction": fraction_b}), np.random.default_rng(1), ["T"], [])
        for sog_mps in (0.5, 1.5, 3.0, 9.0, 13.0):        # 1 to 25 kn at usv scale
            for rot_deg_s in (0.0, 1.0):
                usv_s = at_usv.interval_s("T", sog_mps, rot_deg_s)
                assert at_model.interval_s("T", sog_mps * k_v, rot_deg_s / k_t) == pytest.approx(usv_s * k_t), \
                    (fraction_b, sog_mps, rot_deg_s)
    # the usv world's Class B ship at 1.5 m/s reports every 30 s; the model standing for her
    # every 30 s of usv time, not every 3 min (her model speed is under 2 kn)
    model_b = AisChannel(SeaSpec(**{**model, "ais_class_b_fraction": 1.0}), np.random.default_rng(1), ["T"], [])
    assert 1.5 * k_v / KNOT_MPS < 2.0 and model_b.interval_s("T", 1.5 * k_v, 0.0) == pytest.approx(30.0 * k_t)
    assert nearest_scale(3.0).name == "model" and nearest_scale(50.0).name == "usv" and nearest_scale(900).name == "ship"


@pytest.mark.slow   # two CLI runs of whole suites
def test_the_cli_sails_a_file_and_a_suite_at_sea(tmp_path, scenarios_dir, capsys):
    import json

    from usv_guidance.cli import main

    out = tmp_path / "sea.json"
    from importlib import resources

    harbour = Path(str(resources.files("usv_guidance") / "data" / "demo_harbour.toml"))   # 50 m: the usv sea
    assert main(["simulate", str(harbour), "--sea", "2", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["collisions"] == 0 and data["all_reached_goal"] and data["min_separation_m"] > 50.0
    assert main(["simulate", str(harbour), "--json", str(tmp_path / "calm.json")]) == 0
    calm = json.loads((tmp_path / "calm.json").read_text())
    assert calm["vessels"][0]["track"] != data["vessels"][0]["track"]       # the sea changed what she did
    capsys.readouterr()
    assert main(["simulate", str(scenarios_dir / "head_on.toml"), "--sea", "-1"]) == 2
    assert capsys.readouterr().err.strip().endswith("--sea: must be 0 or more, not -1")
    assert main(["evaluate", "imazu", "--scale", "usv", "--sea", "3", "--no-plots", "--workers", "1",
                 "--out", str(tmp_path / "ev")]) == 0
    runs = json.loads((tmp_path / "ev" / "results.json").read_text())["runs"]
    assert len(runs) == 22 and all("at sea:" in r["description"] for r in runs)
    assert any(" turns " in r["description"] or " stops " in r["description"] for r in runs)


def _harbour(**changes) -> dict:
    import tomllib
    from importlib import resources

    data = tomllib.loads((resources.files("usv_guidance") / "data" / "demo_harbour.toml").read_text())
    for key, value in changes.items():
        if value is None:
            data.pop(key, None)
        else:
            data[key] = value
    return data


def test_at_sea_the_planner_keeps_the_chart_s_margin_from_a_scenario_s_rocks():
    """In still water a scenario's obstacles are planned exactly (the paper's scenarios are drawn
    to them); at sea the planner keeps from them what the daemon keeps from a charted danger
    (her turning radius, at least a cell: 10 m on the harbour's 10 m grid), while she grounds on
    the rocks alone; [grid] margin_m sets it, and a bad one is refused by name."""
    still = parse_scenario(_harbour())
    assert still.grid.margin_m == 0.0 and not still.grid.has_margin
    sea = parse_scenario(_harbour(sea={"seed": 1}))
    assert sea.grid.margin_m == pytest.approx(10.0)
    planned, hard = sea.grid.build(), sea.grid.build_hard()
    assert np.array_equal(hard.occupied, still.grid.build().occupied)
    assert planned.occupied.sum() > hard.occupied.sum() and (planned.occupied >= hard.occupied).all()
    # off the islet's southern cells: the next cell south is the planner's rock now, not the sea bed
    assert planned.is_occupied(np.array([150.0]), np.array([-525.0]))[0]
    assert not hard.is_occupied(np.array([150.0]), np.array([-525.0]))[0]
    grid = dict(_harbour()["grid"], margin_m=0.0)
    assert parse_scenario(_harbour(sea={"seed": 1}, grid=grid)).grid.margin_m == 0.0
    with pytest.raises(ScenarioError, match="grid.margin_m"):
        parse_scenario(_harbour(grid=dict(grid, margin_m=-3.0)))


@pytest.mark.parametrize("seed", [2, 4])
def test_the_harbour_at_sea_never_grounds(seed):
    """Seeds 4 (before the closed-form prediction) and 2 (after it) ran her onto the southern
    islet at sea: a hull at 60 % of its model's turn rate and a noisy fix grazed a rock the plan
    passed a few metres off. With the chart's margin kept she arrives, clear of both ships."""
    result = simulate(parse_scenario(_harbour(sea={"seed": seed})))
    usv = next(v for v in result.vessels if v.spec.name == "USV")
    assert not usv.grounded and usv.arrived
    assert result.collisions == 0 and result.min_separation_m > 50.0
