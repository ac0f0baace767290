import json
import math
from pathlib import Path

import pytest

from usv_guidance.cost import CostWeights, voyage_cost
from usv_guidance.grid import OccupancyGrid
from usv_guidance.guidance import Guidance, Snapshot
from usv_guidance.kinematics import KinematicState, VesselLimits, step
from usv_guidance.messages import OwnShip
from usv_guidance.planners import make_planner
from usv_guidance.scenario import load_scenario, parse_scenario
from usv_guidance.sim.metrics import inflection_points, path_length_m
from usv_guidance.sim.world import simulate


def test_inflection_points_merge_collinear_and_drop_stops():
    pts = [(0, 0), (1, 1), (2, 2), (2, 2), (3, 2), (4, 2), (4, 3)]
    assert inflection_points(pts) == 2
    assert path_length_m(pts) == pytest.approx(2 * math.sqrt(2) + 3)
    assert inflection_points([(0, 0), (5, 0)]) == 0


def test_cost_eq15():
    c = voyage_cost(100.0, 90.0, 50.0, CostWeights(alpha=1.0, beta=1.0, turn_cost_m_per_deg=0.01))
    assert c["price_m"] == pytest.approx(100.9) and c["total"] == pytest.approx(150.9)
    assert voyage_cost(100.0, 0.0, 50.0, CostWeights(alpha=2.0, beta=0.5))["total"] == pytest.approx(225.0)


def test_simulation_is_deterministic(scenarios_dir):
    a = simulate(load_scenario(scenarios_dir / "local_optimum.toml")).to_json()
    b = simulate(load_scenario(scenarios_dir / "local_optimum.toml")).to_json()
    assert json.dumps(a) == json.dumps(b)


def test_guidance_sails_waypoints_in_order():
    grid = OccupancyGrid(30, 30).mark_cells([(15, y) for y in range(5, 25)])
    wps = [(5.5, 25.5), (25.5, 25.5), (25.5, 5.5)]
    g = Guidance(make_planner("lsda-apf", grid), wps, 1.0)
    state = KinematicState(5.5, 5.5, 0.0, 1.0)
    reached = []
    for t in range(400):
        sp = g.step(Snapshot(OwnShip(state.east_m, state.north_m, state.heading_deg, state.speed_mps, float(t))))
        if not reached or reached[-1] != sp.waypoint_index:
            reached.append(sp.waypoint_index)
        if sp.mode == "arrived":
            break
        state = step(state, sp.heading_deg, sp.speed_mps, 1.0, VesselLimits())
    assert g.finished and reached == [0, 1, 2]
    assert math.hypot(state.east_m - 25.5, state.north_m - 5.5) <= 0.5


def test_a_waypoint_with_its_own_acceptance_radius_counts_as_reached_there():
    """NAV_WAYPOINT param2: within 4 m of the first waypoint the boat turns for the next one
    (and holds there first when told to); without a radius of its own a waypoint is sailed
    to the planner's half cell."""
    grid = OccupancyGrid(60, 60)
    wps = [(30.5, 40.5), (50.5, 40.5)]
    g = Guidance(make_planner("lsda-apf", grid), wps, 1.0, holds_s=[5.0, None], acceptances_m=[4.0, None])
    state = KinematicState(30.5, 5.5, 0.0, 1.0)
    first_leg_end, hold_steps = None, 0
    for t in range(200):
        sp = g.step(Snapshot(OwnShip(state.east_m, state.north_m, state.heading_deg, state.speed_mps, float(t))))
        hold_steps += sp.mode == "hold"
        if first_leg_end is None and (sp.mode == "hold" or sp.waypoint_index == 1):
            first_leg_end = (state.east_m, state.north_m)
        if sp.mode == "arrived":
            break
        state = step(state, sp.heading_deg, sp.speed_mps, 1.0, VesselLimits())
    d_first = math.hypot(first_leg_end[0] - 30.5, first_leg_end[1] - 40.5)
    assert 3.0 < d_first <= 4.0          # reached at its radius, not sailed on to the half cell
    assert 4 <= hold_steps <= 6          # and held there for its 5 s
    assert g.finished and math.hypot(state.east_m - 50.5, state.north_m - 40.5) <= 0.5


def test_many_vessels_with_scenery_ships():
    # six guided boats cross a square; two straight ships pass through each other (scenery)
    vessels = []
    for k, (s, g) in enumerate([((2, 20), (38, 20)), ((38, 22), (2, 22)), ((20, 2), (20, 38)),
                                ((22, 38), (22, 2)), ((3, 3), (37, 37)), ((37, 3), (3, 37))]):
        vessels.append({"name": f"B{k}", "start_m": [s[0] + 0.5, s[1] + 0.5], "goal_m": [g[0] + 0.5, g[1] + 0.5],
                        "speed_mps": 1.0})
    vessels += [
        {"name": "S1", "start_m": [-20.0, 10.0], "heading_deg": 90.0, "speed_mps": 1.5, "guidance": "straight"},
        {"name": "S2", "start_m": [60.0, 10.0], "heading_deg": 270.0, "speed_mps": 1.5, "guidance": "straight"},
    ]
    scn = parse_scenario({"name": "crowd", "safe_distance_m": 3.0, "lookahead_s": 5.0, "max_time_s": 300.0,
                          "grid": {"width": 41, "height": 41}, "vessel": vessels})
    r = simulate(scn)
    assert r.all_reached_goal
    assert r.collisions == 0
    assert not r.vessel("S1").collided and not r.vessel("S2").collided  # they met, but are scenery
    assert r.vessel("S1").track[-1][1] > 40.0                           # and sailed on off the grid
    guided = [v for v in r.vessels if v.guided]
    assert min(v.min_separation_m for v in guided) >= scn.collision_distance_m
    assert sum(len(v.encounters) for v in guided) > 0


def test_collision_is_counted_when_a_ship_rams_a_boat():
    # G (classic APF: no COLREGS, sees S only within rho0) is run down by a fast straight ship
    scn = parse_scenario({"name": "ram", "max_time_s": 60.0, "grid": {"width": 30, "height": 10},
                          "vessel": [{"name": "G", "start_m": [5.5, 5.5], "goal_m": [28.5, 5.5], "speed_mps": 0.3,
                                      "guidance": "apf"},
                                     {"name": "S", "start_m": [29.5, 5.5], "heading_deg": 270.0, "speed_mps": 3.0,
                                      "guidance": "straight"}]})
    r = simulate(scn)
    assert r.vessel("G").collided and r.vessel("S").collided
    assert r.collisions == 2 and r.min_separation_m < scn.collision_distance_m
    assert not r.all_reached_goal


@pytest.mark.parametrize("offset_m, hit", [(0.45, True), (0.55, False)])
def test_a_pass_counts_as_a_collision_only_inside_the_collision_distance(offset_m, hit):
    """A straight ship passing the boat (classic APF: she does not see it coming) on a parallel
    course ``offset_m`` off, either side of the 0.5 m collision distance: the closest approach
    within a step is that offset, and only inside the distance is it a collision of both."""
    scn = parse_scenario({"name": "graze", "max_time_s": 60.0, "grid": {"width": 30, "height": 10},
                          "vessel": [{"name": "G", "start_m": [5.5, 5.5], "goal_m": [28.5, 5.5], "speed_mps": 0.3,
                                      "guidance": "apf"},
                                     {"name": "S", "start_m": [29.5, 5.5 + offset_m], "heading_deg": 270.0,
                                      "speed_mps": 3.0, "guidance": "straight"}]})
    assert scn.collision_distance_m == 0.5
    r = simulate(scn)
    assert r.min_separation_m == pytest.approx(offset_m, abs=1e-9)
    assert r.vessel("G").collided is hit and r.vessel("S").collided is hit and r.collisions == 2 * hit


def test_a_berthed_vessel_is_not_run_down_by_blind_scenery():
    """A vessel that has arrived has finished its run: a straight ship (which cannot see) that
    later sails over the berth is not a collision of that run. The same ship meeting the
    vessel under way is one (``test_collision_is_counted_when_a_ship_rams_a_boat``)."""
    scn = parse_scenario({"name": "berth", "max_time_s": 120.0, "grid": {"width": 40, "height": 60},
                          "vessel": [{"name": "G", "start_m": [5.5, 40.5], "goal_m": [10.5, 40.5], "speed_mps": 1.0,
                                      "heading_deg": 90.0},
                                     {"name": "S", "start_m": [10.5, 0.5], "heading_deg": 0.0, "speed_mps": 0.5,
                                      "guidance": "straight"},
                                     # still at sea, so the run goes on after G has berthed
                                     {"name": "H", "start_m": [35.5, 2.5], "goal_m": [35.5, 57.5], "speed_mps": 0.5,
                                      "heading_deg": 0.0}]})
    r = simulate(scn)
    g = r.vessel("G")
    assert g.arrived and g.time_s < 10.0      # berthed long before S comes by at about 80 s
    assert not g.collided and r.collisions == 0
    assert r.vessel("S").track[-1][2] > 42.0   # S did sail through the berth


def test_reversals_count_a_turn_back_within_one_manoeuvre_time():
    from usv_guidance.sim.metrics import reversals, turns

    def track(headings):
        return [[float(t), 0.0, 0.0, h, 1.0] for t, h in enumerate(headings)]

    zigzag = [0, 10, 20, 30, 30, 20, 10, 0, -10, 0, 10, 20]      # +30, then -40 at t=4, then +30 at t=8
    assert [round(a) for _, a in turns(track(zigzag))] == [30, -40, 30]
    assert reversals(track(zigzag), manoeuvre_s=10.0) == 2
    assert reversals(track(zigzag), manoeuvre_s=3.0) == 0        # each turn back came later than that
    held = [0, 10, 20, 30] + [30] * 20 + [20, 10, 0]               # altered, held, came back after it
    assert reversals(track(held), manoeuvre_s=10.0) == 0
    wobble = [0, 2, 0, 2, 0, 2, 0]                                 # under 10 deg: not a turn
    assert reversals(track(wobble), manoeuvre_s=10.0) == 0


def test_flip_flops_count_a_command_that_undoes_the_one_before():
    from usv_guidance.sim.metrics import flip_flop

    def count(commands):
        last, n = (), 0
        for h in commands:
            last, k = flip_flop(last, h)
            n += k
        return n

    assert count([0, 60, 0, 60, 0]) == 3               # 60 off, back; and again, each way
    assert count([348, 45, 330, 45, 330]) == 2         # usv random-1-0067 at sea: 45 <-> 330 (348 -> 330 is 18 deg)
    assert count([0, 30, 60, 90]) == 0                 # a turn in steps: never back
    assert count([0, 60, 60, 0]) == 0                  # held for a step before coming back
    assert count([0, 25, 0, 25]) == 0                  # under 30 deg off: not readily apparent
    assert count([355, 40, 5]) == 1                    # across north
    assert count([0, 60, 15]) == 0                     # back, but not within 10 deg


def test_the_suite_report_counts_flip_flops_per_run():
    from usv_guidance.eval.report import summary, table

    base = {"scenario": "x", "vessel": "OWN", "targets": 1, "collided": False, "near_miss": False,
            "min_separation_m": 60.0, "safe_distance_m": 30.0, "reached_goal": True, "time_s": 100.0,
            "path_efficiency": 1.0, "compliant": 1, "encounter_count": 1, "encounters": [], "reversals": 0}
    rows = [dict(base, flip_flops=3), dict(base, scenario="y", flip_flops=0), dict(base, scenario="z", flip_flops=2)]
    s = summary(rows)
    assert s["flip_flops"] == 5 and s["runs_flip_flopping"] == 2
    assert "steadiness: 5 commands undid the one before (30 deg or more off it, then back within 10 deg) in 2 runs" \
        in table(rows, s)


def test_the_plot_says_what_its_marks_mean_and_the_safe_distance_it_draws(scenarios_dir, monkeypatch, tmp_path):
    """Issue 30: the title read "dashed circles of diameter m at closest approach" with no number,
    the legend did not explain the markers, and the legend sat over the top-left corner (a
    goal there was hidden). Now the title gives the safe distance, the legend (below the
    chart) names every mark and the circles' size, and the distance label sits beside the line
    joining the two vessels, not on it."""
    from usv_guidance.scenario import load_scenario
    from usv_guidance.sim import plot
    from usv_guidance.sim.world import simulate

    figs = []
    monkeypatch.setattr(plot, "save_png", lambda fig, out: figs.append(fig) or Path(out))
    plot.plot_result(simulate(load_scenario(scenarios_dir / "crossing.toml")), tmp_path / "x.png")
    (fig,) = figs
    ax = fig.axes[0]
    assert ax.get_title() == "crossing: 0 collisions, min separation 2.55 m (safe distance 2 m)"
    legend = ax.get_legend()
    labels = [t.get_text() for t in legend.get_texts()]
    assert labels == ["USV1 (lsda-apf): arrived", "USV2 (lsda-apf): arrived", "start", "every 5 s",
                      "encounter begins (rule, action)", "goal",
                      "closest approach: circles 2 m across round each (safe distance)"]
    assert legend.get_bbox_to_anchor().y1 < ax.get_window_extent().y0 + 1      # below the chart
    (label,) = [a for a in ax.texts if a.get_text().endswith(" s") and " m at " in a.get_text()]
    assert label.get_text() == "2.5 m at 25 s" and abs(label.xyann[1]) > 10      # pushed off the east-west line
