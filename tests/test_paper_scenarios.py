"""The five scenarios of the paper's Sec. 4.2, as shipped in mission_files/scenarios."""

import pytest
from helpers import encounter_window, heading_changes_during, track_never_touches_rocks

from usv_guidance.scenario import load_scenario
from usv_guidance.sim.reference import astar_reference
from usv_guidance.sim.world import simulate

PAPER = ["local_optimum", "head_on", "crossing", "overtaking", "static_obstacles"]


@pytest.fixture(scope="module")
def runs(request):
    from conftest import SCENARIOS

    return {name: simulate(load_scenario(SCENARIOS / f"{name}.toml")) for name in PAPER}


@pytest.mark.parametrize("name", PAPER)
def test_every_vessel_arrives_safely(runs, name):
    result = runs[name]
    grid = result.scenario.grid.build()
    assert result.all_reached_goal
    assert result.collisions == 0
    for run in result.vessels:
        assert not run.grounded and not run.left_grid
        assert track_never_touches_rocks(run, grid)
    # the rules keep every pair beyond the safe distance m, not merely out of contact
    assert result.min_separation_m >= result.scenario.safe_distance_m


def first_encounter(run):
    return next(e for e in run.encounters if e["event"] == "start")


def assert_altered_to_starboard(result, me, other):
    """A readily apparent starboard alteration (Rule 8), and never to port until the
    closest approach has passed."""
    run = result.vessel(me)
    t0, t1 = encounter_window(run, other)
    i, j = result.vessels.index(run), result.vessels.index(result.vessel(other))
    t_cpa = result.closest[(min(i, j), max(i, j))][1]
    changes = heading_changes_during(run, t0, min(t1, t_cpa))
    assert max(changes) >= 30.0, changes
    assert min(changes) > -5.0, changes


def assert_kept_course_and_speed(run, other):
    t0, t1 = encounter_window(run, other)
    rows = [r for r in run.track if t0 <= r[0] <= t1]
    assert all(abs(r[3] - rows[0][3]) < 1e-6 for r in rows)
    assert all(abs(r[4] - rows[0][4]) < 1e-6 for r in rows)


def test_head_on_both_alter_to_starboard(runs):
    r = runs["head_on"]
    for me, other in (("USV1", "USV2"), ("USV2", "USV1")):
        e = first_encounter(r.vessel(me))
        assert (e["type"], e["action"]) == ("head-on", "alter to starboard")
        assert_altered_to_starboard(r, me, other)


def test_crossing_give_way_alters_stand_on_keeps(runs):
    r = runs["crossing"]
    e1, e2 = first_encounter(r.vessel("USV1")), first_encounter(r.vessel("USV2"))
    assert (e1["type"], e1["action"]) == ("crossing-give-way", "alter to starboard")
    assert (e2["type"], e2["action"]) == ("crossing-stand-on", "keep course and speed")
    assert_altered_to_starboard(r, "USV1", "USV2")
    assert_kept_course_and_speed(r.vessel("USV2"), "USV1")


def test_overtaking_vessel_alters_to_starboard_overtaken_keeps(runs):
    r = runs["overtaking"]
    e1, e2 = first_encounter(r.vessel("USV1")), first_encounter(r.vessel("USV2"))
    assert (e1["type"], e1["action"]) == ("overtaking", "alter to starboard")
    assert (e2["type"], e2["action"]) == ("overtaken", "keep course and speed")
    assert_altered_to_starboard(r, "USV1", "USV2")
    assert_kept_course_and_speed(r.vessel("USV2"), "USV1")


def test_local_optimum_escaped_and_usv2_gives_way(runs):
    r = runs["local_optimum"]
    assert r.vessel("USV1").discrimination_steps > 0     # the discrimination mechanism fired
    e2 = first_encounter(r.vessel("USV2"))
    assert (e2["type"], e2["action"]) == ("crossing-give-way", "alter to starboard")
    assert_altered_to_starboard(r, "USV2", "USV1")


def test_classic_apf_is_stuck_in_the_local_optimum():
    from conftest import SCENARIOS

    r = simulate(load_scenario(SCENARIOS / "local_optimum.toml"), planner="apf")
    usv1 = r.vessel("USV1")
    assert not usv1.arrived and not usv1.grounded
    assert usv1.last_mode == "stuck"
    x, y = usv1.track[-1][1:3]
    assert 9.0 <= x <= 13.0 and 9.0 <= y <= 13.0   # in the cup, near (11.5, 11.5)


def test_static_scenario_against_astar_table3(runs):
    r = runs["static_obstacles"]
    data = r.to_json()["vessels"][0]
    grid = r.scenario.grid.build()
    spec = r.scenario.vessels[0]
    ref = astar_reference(grid, spec.start_m, spec.goal_m)
    print(f"LSDA-APF {data['path_length_m']:.2f} m / {data['inflection_points']} inflections; "
          f"A* {ref['path_length_m']:.2f} m / {ref['inflection_points']}")
    assert data["path_length_m"] <= 1.05 * ref["path_length_m"]
    assert data["inflection_points"] <= ref["inflection_points"]
