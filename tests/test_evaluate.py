"""Evaluation suites: paper and Imazu in full, 200 random encounters, Dask equals local."""

import csv
import json

import pytest

from usv_guidance.cli import main
from usv_guidance.eval.imazu import cases, imazu_scenarios
from usv_guidance.eval.random_suite import random_scenarios
from usv_guidance.eval.scales import SCALES
from usv_guidance.eval.runner import run_suite
from usv_guidance.scenario import parse_scenario


def load(out):
    return json.loads((out / "results.json").read_text())


def test_imazu_table_has_the_22_published_cases_with_their_repeats():
    c = cases()
    assert sorted(c) == list(range(1, 23))
    assert c[5] == c[8] and c[15] == c[22]
    assert [len(c[k]) for k in (1, 5, 13)] == [1, 2, 3]
    for spec in imazu_scenarios():
        scn = parse_scenario(spec)
        own = scn.vessels[0]
        for t in scn.vessels[1:]:  # holding course and speed, every ship reaches (0, 0) with the own ship
            import math

            t_own = abs(own.start_m[1]) / own.speed_mps
            ve = t.speed_mps * math.sin(math.radians(t.heading_deg))
            vn = t.speed_mps * math.cos(math.radians(t.heading_deg))
            at = (t.start_m[0] + ve * t_own, t.start_m[1] + vn * t_own)
            assert math.hypot(*at) < 60.0, (scn.name, t.name, at)


@pytest.mark.parametrize("suite", ["paper", "imazu"])
def test_paper_and_imazu_suites_no_collision_every_own_ship_arrives(suite, tmp_path, capsys):
    out = tmp_path / suite
    assert main(["evaluate", suite, "--out", str(out), "--workers", "2", "--no-plots"]) == 0
    data = load(out)
    s = data["summary"]
    assert s["collisions"] == 0 and s["runs"] == len(data["runs"]) > 0
    assert all(r["reached_goal"] for r in data["runs"])
    assert s["encounters"] > 0
    for r in data["runs"]:
        for e in r["encounters"]:   # compliance is reported for every encounter
            assert isinstance(e["compliant"], bool) and e["detail"]
    with open(out / "results.csv") as fh:
        assert len(list(csv.DictReader(fh))) == len(data["runs"])
    for name in ("success_by_type.png", "min_separation.png", "path_efficiency.png"):
        assert (out / name).read_bytes()[:4] == b"\x89PNG"
    assert "collision rate 0.000" in capsys.readouterr().out


@pytest.mark.slow
def test_random_200_seed_1_no_collision_in_single_target_encounters(tmp_path, capsys):
    """At the paper's scale (``model``): the same 200 geometries as at ship scale, in units of
    the safe distance, in a sixth of the time (the ship and usv scales have their 1000-run
    tables in the README, and their regressions in tests/test_seamanship.py)."""
    out = tmp_path / "random"
    assert main(["evaluate", "random", "--count", "200", "--seed", "1", "--scale", "model", "--out", str(out),
                 "--workers", "2", "--no-plots"]) == 0
    printed = capsys.readouterr().out
    assert "collision rate" in printed
    runs = [r for r in load(out)["runs"] if r["vessel"] == "OWN"]   # cooperating targets have rows too
    assert len(runs) == 200
    single = [r for r in runs if r["targets"] == 1]
    assert len(single) > 20
    assert sum(r["collided"] for r in single) == 0
    assert all(r["reached_goal"] for r in single)


def test_random_suites_are_reproducible_and_put_targets_on_collision_courses():
    a, b = random_scenarios(20, seed=7), random_scenarios(20, seed=7)
    assert a == b and a != random_scenarios(20, seed=8)
    for kind in ("head-on", "crossing-starboard", "crossing-port", "overtaking", "overtaken"):
        specs = random_scenarios(5, seed=3, kind=kind)
        for spec in specs:
            own = spec["vessel"][0]
            (t,) = spec["vessel"][1:]
            import math

            # both holding course and speed, the closest approach is under the collision distance
            v = own["speed_mps"]
            best = min(math.hypot(t["start_m"][0] + t["speed_mps"] * s * math.sin(math.radians(t["heading_deg"])),
                                  t["start_m"][1] + t["speed_mps"] * s * math.cos(math.radians(t["heading_deg"]))
                                  - (own["start_m"][1] + v * s)) for s in range(0, 2000, 2))
            assert best < spec["collision_distance_m"]


def test_every_guided_vessel_of_a_random_run_has_three_times_its_straight_passage():
    import math

    specs = random_scenarios(200, seed=5, scale=SCALES["model"])
    guided = [(spec, v) for spec in specs for v in spec["vessel"] if "goal_m" in v]
    assert sum(1 for _, v in guided if v["name"] != "OWN") >= 20        # cooperating ships among them
    for spec, v in guided:
        assert spec["max_time_s"] >= 3.0 * math.dist(v["start_m"], v["goal_m"]) / v["speed_mps"] - 1e-9


def test_the_time_traffic_holds_a_goal_after_she_could_be_there_is_added_to_the_run():
    import math

    from usv_guidance.eval.random_suite import goal_held_s

    m = 30.0
    # a ship crossing 18 m from the goal at 2 m/s is within 30 m of it for 2 * 24 / 2 = 24 s,
    # from t = 50 - 12 to 50 + 12 s
    ship = {"start_m": [-100.0, 18.0], "heading_deg": 90.0, "speed_mps": 2.0}
    assert goal_held_s((0.0, 0.0), [ship], m, 0.0, 1000.0) == pytest.approx(24.0)
    # only what comes after the own ship could first be there counts, and only up to the end
    assert goal_held_s((0.0, 0.0), [ship], m, 45.0, 1000.0) == pytest.approx(17.0)
    assert goal_held_s((0.0, 0.0), [ship], m, 45.0, 55.0) == pytest.approx(10.0)
    assert goal_held_s((0.0, 0.0), [ship], m, 70.0, 1000.0) == 0.0
    # two ships over the goal at once count once; a ship that never comes near, never
    other = {"start_m": [18.0, -100.0], "heading_deg": 0.0, "speed_mps": 2.0}
    far = {"start_m": [-100.0, 40.0], "heading_deg": 90.0, "speed_mps": 2.0}
    assert goal_held_s((0.0, 0.0), [ship, other, far], m, 0.0, 1000.0) == pytest.approx(24.0)
    lying = {"start_m": [10.0, 0.0], "heading_deg": 0.0, "speed_mps": 0.0}
    assert goal_held_s((0.0, 0.0), [lying], m, 5.0, 100.0) == pytest.approx(95.0)
    # a leg of a route counts only while she sails it: the crossing ship on a leg that ends at
    # 45 s (and a second leg that takes her away north from there)
    from usv_guidance.eval.trafficgen import legs

    route = [[-100.0, 18.0], [-10.0, 18.0], [-10.0, 1000.0]]
    first, second = legs(route, 2.0)
    assert first["between_s"] == (0.0, 45.0) and second["between_s"][1] == math.inf
    assert second["start_m"] == pytest.approx([-10.0, 18.0 - 2.0 * 45.0])    # where that line puts her at 0 s
    # the first leg brings her to 30 m of the goal at 38 s; the second leaves it when she is
    # 30 m from it, at 45 + (sqrt(30^2 - 10^2) - 18) / 2 s
    held = 45.0 + (math.sqrt(30.0 ** 2 - 10.0 ** 2) - 18.0) / 2.0 - 38.0
    assert goal_held_s((0.0, 0.0), [first, second], m, 0.0, 1000.0) == pytest.approx(held)
    # a route whose last leg has no length: she stops where it ends and lies there (sail_on)
    stopped = legs([[-100.0, 18.0], [-10.0, 18.0], [-10.0, 18.0]], 2.0)
    assert stopped[-1] == {"start_m": [-10.0, 18.0], "heading_deg": 0.0, "speed_mps": 0.0, "between_s": (45.0, math.inf)}
    assert goal_held_s((0.0, 0.0), stopped, m, 0.0, 1000.0) == pytest.approx(1000.0 - 38.0)
    # in a suite: every run lasts at least three straight passages plus what its goal is held
    for spec in random_scenarios(100, seed=2, scale=SCALES["usv"]):
        own = spec["vessel"][0]
        straight_s = math.dist(own["start_m"], own["goal_m"]) / own["speed_mps"]
        ships = [v for v in spec["vessel"][1:] if "goal_m" not in v]
        held = goal_held_s(own["goal_m"], ships, spec["safe_distance_m"], straight_s, spec["max_time_s"])
        assert spec["max_time_s"] >= 3.0 * straight_s + held - 1e-6


def test_scenario_plots_and_a_folder_suite(tmp_path):
    folder = tmp_path / "suite"
    folder.mkdir()
    from conftest import SCENARIOS

    for name in ("crossing", "head_on"):
        (folder / f"{name}.toml").write_text((SCENARIOS / f"{name}.toml").read_text())
    out = tmp_path / "out"
    assert main(["evaluate", str(folder), "--out", str(out), "--workers", "1"]) == 0
    assert {p.name for p in (out / "scenarios").iterdir()} == {"crossing.png", "head-on.png"}
    (folder / "bad.toml").write_text("name = 'x'\nwat = 1\n")
    assert main(["evaluate", str(folder), "--out", str(out)]) == 2


@pytest.mark.slow
def test_dask_cluster_gives_the_local_results_result_for_result():
    distributed = pytest.importorskip("dask.distributed")
    specs = random_scenarios(6, seed=11)
    local = run_suite(specs, workers=1)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  host="127.0.0.1") as cluster:
        remote = run_suite(specs, scheduler=cluster.scheduler_address)
    assert json.dumps(remote, sort_keys=True, default=str) == json.dumps(local, sort_keys=True, default=str)
