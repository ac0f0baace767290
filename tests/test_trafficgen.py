"""DNV trafficgen's 55 baseline situations (maritime-schema 0.2 JSON in ../shared/testdata/trafficgen)
as scenarios: the own ship's route and the targets in a local frame from their lat/lon, the scale
table's safe distance and hull, targets that follow their waypoints."""

import json
import math
import os
import shutil
from pathlib import Path

import pytest

from usv_guidance.errors import ScenarioError
from usv_guidance.eval.scales import SCALES
from usv_guidance.eval.trafficgen import situation_scenario, trafficgen_scenarios
from usv_guidance.scenario import parse_scenario
from usv_guidance.sim.world import simulate

TRAFFICGEN = Path(__file__).resolve().parent.parent.parent / "shared" / "testdata" / "trafficgen"
pytestmark = pytest.mark.skipif(not TRAFFICGEN.exists() and not os.environ.get("CI"),
                                reason="../shared/testdata is not beside the checkout")
KN = 1852.0 / 3600.0


def test_situation_10_in_the_local_frame():
    """HO, OT-SO: a ferry at 10 kn north 5 NM; a ship head-on at 9.9 kn; a faster one astern."""
    s = situation_scenario(TRAFFICGEN / "traffic_situation_10.json")
    own, ho, ot = s["vessel"]
    assert own["name"] == "BASTO VI" and own["guidance"] == "lsda-apf"
    assert own["start_m"] == [0.0, 0.0] and abs(own["goal_m"][0]) < 1.0
    assert own["goal_m"][1] == pytest.approx((58.8465724 - 58.763449) * 111_400, rel=0.01)   # ~5 NM north
    assert own["speed_mps"] == pytest.approx(10.0 * KN) and own["length_m"] == 122.0 and own["beam_m"] == 20.0
    assert own["max_turn_rate_deg_s"] == SCALES["ship"].max_turn_rate_deg_s
    assert ho["guidance"] == "straight" and ho["speed_mps"] == pytest.approx(9.9 * KN)
    assert ho["heading_deg"] == pytest.approx(180.0, abs=0.1) and ho["length_m"] == 178.0
    assert ot["speed_mps"] == pytest.approx(16.9 * KN) and ot["start_m"][1] < 0.0      # astern of her, faster
    assert s["safe_distance_m"] == pytest.approx(926.0) and s["grid"]["geo_origin"] == [58.763449, 10.490654]
    passage = own["goal_m"][1] / own["speed_mps"]
    assert s["max_time_s"] == pytest.approx(1.5 * passage + 10.0, rel=1e-3)
    parse_scenario(s)


def test_a_smaller_scale_keeps_the_geometry():
    ship = situation_scenario(TRAFFICGEN / "traffic_situation_10.json")
    usv = situation_scenario(TRAFFICGEN / "traffic_situation_10.json", SCALES["usv"])
    k_d, k_v = 60.0 / 1852.0, 2.0 / 5.0
    for a, b in zip(ship["vessel"], usv["vessel"]):
        assert b["start_m"] == pytest.approx([x * k_d for x in a["start_m"]])
        assert b["speed_mps"] == pytest.approx(a["speed_mps"] * k_v)
        assert b["heading_deg"] == pytest.approx(a["heading_deg"])
    assert usv["safe_distance_m"] == pytest.approx(30.0) and "geo_origin" not in usv["grid"]
    parse_scenario(usv)


def test_static_data_that_is_not_sound_is_taken_as_unknown(tmp_path):
    data = json.loads((TRAFFICGEN / "traffic_situation_01.json").read_text())
    data["ownShip"]["static"]["dimensions"] = [122, 20]                 # not a table: no size
    data["targetShips"][0]["static"] = {"dimensions": {"length": True, "width": float("nan")}, "mmsi": "x"}
    odd = tmp_path / "odd.json"
    odd.write_text(json.dumps(data))
    own, target = situation_scenario(odd)["vessel"]
    assert "length_m" not in own and "beam_m" not in own
    assert not {"length_m", "beam_m", "mmsi"} & set(target)


def test_the_targets_follow_their_waypoints_and_she_keeps_clear():
    spec = situation_scenario(TRAFFICGEN / "traffic_situation_01.json")
    result = simulate(parse_scenario(spec))
    own = result.vessels[0]
    target = result.vessels[1]
    assert own.arrived and not own.collided and result.min_separation_m > 926.0
    end_m = (target.spec.waypoints_m or [target.spec.goal_m])[-1]    # where the file's leg ends
    passed = min(math.hypot(x[1] - end_m[0], x[2] - end_m[1]) for x in target.track)
    assert passed <= 50.0                                                 # she sailed her leg to its end
    last = target.track[-1]
    assert not target.arrived and last[4] == pytest.approx(target.spec.speed_mps)   # and sails on
    # for a goal beyond the situation's waters: never reached, never drawn on its plot as a goal
    grid = spec["grid"]
    (e0, n0), (w, h) = grid["origin_m"], (grid["width"] * grid["cell_size_m"], grid["height"] * grid["cell_size_m"])
    ge, gn = target.spec.goal_m
    assert not (e0 <= ge <= e0 + w and n0 <= gn <= n0 + h)


def test_a_target_sails_on_past_the_end_of_her_leg_not_stops_at_the_own_goal():
    """usv situation 40: target_ship_3's 30-minute leg ends 10 m from the own ship's goal, and
    the run lasts 1.5 x the own ship's passage. Stopped there, as she was, she lay at the goal
    for the rest of the run and the own ship could not arrive (she circled north of it until
    her time ran out). A ship on passage sails on: she passes, and the own ship arrives."""
    spec = situation_scenario(TRAFFICGEN / "traffic_situation_40.json", SCALES["usv"])
    goal = spec["vessel"][0]["goal_m"]
    t3 = next(v for v in spec["vessel"] if v["name"] == "target_ship_3")
    leg_end = (t3["waypoints_m"] or [t3["goal_m"]])[-1]     # where the file's leg ends
    assert math.dist(leg_end, goal) < spec["safe_distance_m"]             # at the own ship's goal
    result = simulate(parse_scenario(spec))
    own = result.vessel(spec["vessel"][0]["name"])
    assert own.arrived and result.collisions == 0
    assert own.min_separation_m >= spec["safe_distance_m"]
    ship3 = result.vessel("target_ship_3")
    assert math.dist(ship3.track[-1][1:3], goal) > spec["safe_distance_m"]   # she sailed on


def test_she_waits_for_a_ship_crossing_her_goal_and_the_run_allows_for_it():
    """usv situation 18: two slow ships she overtakes sail on past the end of their legs and
    cross within m of her goal after she could first be there. She may not arrive while one
    lies there; the run allows that time (the random suite's goal_held_s), and she arrives in
    it -- after 1.5 x her passage -- with no ship within m of the goal as she does."""
    spec = situation_scenario(TRAFFICGEN / "traffic_situation_18.json", SCALES["usv"])
    own_spec = spec["vessel"][0]
    m = spec["safe_distance_m"]
    passage_s = math.dist(own_spec["start_m"], own_spec["goal_m"]) / own_spec["speed_mps"]
    assert spec["max_time_s"] > 1.5 * passage_s + spec["dt_s"] + 10.0
    result = simulate(parse_scenario(spec))
    own = result.vessel(own_spec["name"])
    assert own.arrived and result.collisions == 0 and own.min_separation_m >= m
    assert own.time_s > 1.5 * passage_s                       # the holding was needed
    for ship in result.vessels[1:]:
        at = min(ship.track, key=lambda x: abs(x[0] - own.time_s))
        assert math.dist(at[1:3], own_spec["goal_m"]) >= m, ship.spec.name


@pytest.mark.parametrize("edit, field, words", [
    (lambda d: d["ownShip"]["waypoints"][0]["position"].pop("lat"), "ownShip.waypoints[0].position.lat", "is required"),
    (lambda d: d["targetShips"][0]["waypoints"][0]["leg"].update(sog=-3), "targetShips[0].waypoints[0].leg.sog",
     "must be positive"),
    (lambda d: d["ownShip"]["waypoints"].pop(), "ownShip.waypoints", "at least two waypoints"),
    (lambda d: d.update(targetShips=[]), "targetShips", "at least one target ship"),
])
def test_a_bad_situation_names_its_file_and_field(tmp_path, edit, field, words):
    data = json.loads((TRAFFICGEN / "traffic_situation_01.json").read_text())
    edit(data)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(data))
    with pytest.raises(ScenarioError) as err:
        situation_scenario(bad)
    assert str(err.value).startswith(f"{bad}: {field}: ") and words in str(err.value)
    (tmp_path / "junk.json").write_text("{not json")
    with pytest.raises(ScenarioError, match="junk.json: is not JSON"):
        situation_scenario(tmp_path / "junk.json")


@pytest.mark.slow   # two CLI runs of whole suites
def test_the_cli_evaluates_a_folder_of_situations(tmp_path, capsys):
    from usv_guidance.cli import main

    folder = tmp_path / "situations"
    folder.mkdir()
    for k in (1, 10, 17):
        shutil.copy(TRAFFICGEN / f"traffic_situation_{k:02d}.json", folder)
    assert main(["evaluate", "trafficgen", str(folder), "--no-plots", "--workers", "1", "--out", str(tmp_path / "o")]) == 0
    runs = json.loads((tmp_path / "o" / "results.json").read_text())["runs"]
    assert [r["scenario"] for r in runs] == ["traffic_situation_01", "traffic_situation_10", "traffic_situation_17"]
    assert sum(r["collided"] for r in runs) == 0
    capsys.readouterr()
    assert main(["evaluate", "trafficgen"]) == 2
    assert "give the folder of situations" in capsys.readouterr().err
    assert main(["evaluate", "imazu", str(folder)]) == 2                 # a folder is for trafficgen alone
    assert "a folder is for the trafficgen suite, not imazu" in capsys.readouterr().err
    assert len(trafficgen_scenarios(TRAFFICGEN)) == 55
