import math

import numpy as np
import pytest
from helpers import track_never_touches_rocks
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from layouts import TRAPS

from usv_guidance.errors import PlannerError
from usv_guidance.grid import OccupancyGrid
from usv_guidance.messages import OwnShip
from usv_guidance.planners import make_planner, planner_names
from usv_guidance.planners.astar import astar_path
from usv_guidance.scenario import parse_scenario
from usv_guidance.sim.reference import astar_reference
from usv_guidance.sim.world import simulate


def single(width, height, cells, start, goal, speed=1.0, cell=1.0, planner=None, max_time=600.0, params=None):
    return parse_scenario({**({"planner": params} if params else {}),
        "name": "t", "max_time_s": max_time,
        "grid": {"cell_size_m": cell, "width": width, "height": height, "obstacles": [list(c) for c in cells]},
        "vessel": [{"name": "USV", "start_m": list(start), "goal_m": list(goal), "speed_mps": speed,
                    **({"guidance": planner} if planner else {})}],
    })


def test_registry_names_and_unknown_planner():
    assert {"lsda-apf", "apf", "straight"} <= set(planner_names())
    with pytest.raises(PlannerError, match="unknown planner 'rrt'"):
        make_planner("rrt", OccupancyGrid(5, 5))


def test_move_reports_heading_speed_and_mode():
    grid = OccupancyGrid(20, 20)
    move = make_planner("lsda-apf", grid).plan(OwnShip(2.5, 2.5, 0.0, 1.0), (2.5, 15.5), 1.0)
    assert move.mode == "global" and move.heading_deg == pytest.approx(0.0)
    assert move.speed_mps == pytest.approx(1.0)
    assert move.target_north_m > 2.5 and move.target_east_m == pytest.approx(2.5)
    arrived = make_planner("lsda-apf", grid).plan(OwnShip(2.5, 15.3, 0.0, 1.0), (2.5, 15.5), 1.0)
    assert arrived.mode == "arrived" and arrived.speed_mps == 0.0


# a goal in a notch (rocks on three sides, open toward the start), and one under a reef
NOTCH = [(9, 10), (11, 10), (9, 11), (10, 11), (11, 11), (9, 9), (11, 9)]
REEF = [(9, 11), (10, 11), (11, 11)]


@pytest.mark.parametrize("eta", [4.5, 50.0, 500.0], ids=lambda e: f"eta{e}")
@pytest.mark.parametrize("rocks", [NOTCH, REEF], ids=["notch", "reef"])
def test_goal_next_to_rocks_is_reached_eq12(rocks, eta):
    r = simulate(single(20, 20, rocks, (10.5, 1.5), (10.5, 10.5), params={"eta": eta}))
    assert r.vessels[0].arrived and not r.vessels[0].grounded


def test_goal_next_to_rocks_defeats_classic_repulsion():
    # with a strong repulsion and no goal weighting, the rocks push the vessel off its
    # goal for good (goals non-reachable with obstacles nearby, GNRON); Eq. (12) does not
    r = simulate(single(20, 20, REEF, (10.5, 1.5), (10.5, 10.5), planner="apf", params={"eta": 50.0}))
    assert not r.vessels[0].arrived and r.vessels[0].last_mode == "stuck"


@pytest.mark.parametrize("cell", [0.5, 1.0, 2.0, 5.0], ids=lambda c: f"cell{c}m")
@pytest.mark.parametrize("layout", list(TRAPS), ids=list(TRAPS))
def test_traps_escaped_within_twice_astar(layout, cell):
    scn = parse_scenario(TRAPS[layout](cell))
    r = simulate(scn)
    run = r.vessels[0]
    grid = scn.grid.build()
    assert run.arrived and not run.grounded
    assert run.discrimination_steps > 0  # it really was trapped
    assert track_never_touches_rocks(run, grid)
    ref = astar_reference(grid, run.spec.start_m, run.spec.goal_m)
    length = r.to_json()["vessels"][0]["path_length_m"]
    assert length <= 2.0 * ref["path_length_m"], (length, ref["path_length_m"])


@pytest.mark.parametrize("layout", list(TRAPS), ids=list(TRAPS))
def test_paper_virtual_potential_escapes_but_sails_far(layout):
    wave = simulate(parse_scenario(TRAPS[layout](1.0)))
    paper = simulate(parse_scenario(TRAPS[layout](1.0, escape="virtual")))
    assert paper.vessels[0].arrived and not paper.vessels[0].grounded
    lw = wave.to_json()["vessels"][0]["path_length_m"]
    lp = paper.to_json()["vessels"][0]["path_length_m"]
    assert lp > 3.0 * lw  # filling the basin cell by cell is the slow way out


@pytest.mark.parametrize("layout", list(TRAPS), ids=list(TRAPS))
def test_classic_apf_stuck_in_every_trap(layout):
    r = simulate(parse_scenario(TRAPS[layout](1.0)), planner="apf")
    assert not r.vessels[0].arrived and r.vessels[0].last_mode == "stuck"


def test_fast_vessel_advances_several_cells_but_never_crosses_a_rock():
    # a thin wall with a gap, at 3 cells per step
    wall = [(10, y) for y in range(0, 20) if y not in (9, 10)]
    scn = single(20, 20, wall, (2.5, 3.5), (17.5, 16.5), speed=3.0)
    r = simulate(scn)
    run = r.vessels[0]
    steps = np.diff(np.array([row[1:3] for row in run.track]), axis=0)
    assert np.hypot(steps[:, 0], steps[:, 1]).max() > 2.0  # several cells in one step
    assert run.arrived and track_never_touches_rocks(run, scn.grid.build())


def test_goal_unreachable_is_reported_not_hidden():
    box = [(x, 12) for x in range(8, 13)] + [(x, 16) for x in range(8, 13)] + [(8, y) for y in range(12, 17)] + \
        [(12, y) for y in range(12, 17)]
    r = simulate(single(20, 20, box, (10.5, 2.5), (10.5, 14.5)))
    run = r.vessels[0]
    assert not run.arrived and not run.grounded
    assert run.last_mode == "stuck" and "unreachable" in run.last_reason


@st.composite
def obstacle_fields(draw):
    seed = draw(st.integers(0, 2**32 - 1))
    density = draw(st.floats(0.05, 0.25))
    size = draw(st.integers(12, 30))
    rng = np.random.default_rng(seed)
    occ = rng.random((size, size)) < density
    start, goal = (1, 1), (size - 2, size - 2)
    occ[start] = occ[goal] = False
    return occ, start, goal


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(obstacle_fields(), st.sampled_from([0.5, 1.0, 2.0]))
def test_random_fields_never_ground_never_leave_and_are_honest(field, speed):
    occ, start, goal = field
    n = occ.shape[0]
    grid = OccupancyGrid.from_array(occ)
    cells = [(int(x), int(y)) for x, y in np.argwhere(occ)]
    scn = single(n, n, cells, (start[0] + 0.5, start[1] + 0.5), (goal[0] + 0.5, goal[1] + 0.5), speed=speed,
                 max_time=20.0 * n / speed)
    reachable = astar_path(grid, start, goal) is not None
    r = simulate(scn)
    run = r.vessels[0]
    assert not run.grounded and not run.left_grid
    assert track_never_touches_rocks(run, scn.grid.build())
    if reachable:
        assert run.arrived, (run.last_mode, run.last_reason)
    else:
        assert not run.arrived and run.last_mode in ("stuck", "blocked")
        assert math.isfinite(run.track[-1][1])


@pytest.mark.parametrize("bearing_deg", [270.0, 300.0, 330.0])
def test_a_goal_inside_the_turning_circle_is_reached_not_orbited(bearing_deg):
    """A 2 m/s USV turning at 15 deg/s has a 7.6 m turning radius; a goal 8 m off its beam
    lies inside that circle. It slows until the circle no longer encloses the goal, and
    arrives (half a 5 m cell) instead of circling it."""
    rad = math.radians(bearing_deg)
    goal = [100.0 + 8.0 * math.sin(rad), 100.0 + 8.0 * math.cos(rad)]
    scn = parse_scenario({"name": "orbit", "dt_s": 1.0, "max_time_s": 120.0,
                          "grid": {"cell_size_m": 5.0, "width": 40, "height": 40},
                          "vessel": [{"name": "USV", "start_m": [100.0, 100.0], "goal_m": goal, "speed_mps": 2.0,
                                      "heading_deg": 0.0, "max_turn_rate_deg_s": 15.0, "max_accel_mps2": 0.5}]})
    usv = simulate(scn).vessel("USV")
    assert usv.arrived and usv.time_s < 40.0, (usv.time_s, usv.track[-1])


@pytest.mark.parametrize("scale", [0.2, 1.0, 10.0])
def test_a_boat_carried_into_the_rocks_margin_backs_out_the_shortest_way_and_sails_on(scale):
    """Issue 12, 2 s of link delay: a late command carried the boat 2 m into the occupied cells
    round a rock (its margin, not the rock), and the planner, every candidate segment starting
    in an occupied cell, stopped her there for good ("local minimum with no free candidate").
    Now she turns on the spot away from the rock, backs out to the nearest free cell and sails
    on to her goal round the rock, at every scale."""
    from usv_guidance.kinematics import VesselLimits
    from usv_guidance.planners.base import PlannerConfig

    cell = 10.0 * scale
    grid = OccupancyGrid(200, 200, cell, (-1000.0 * scale, -1000.0 * scale))
    centre, band_m = (150.0 * scale, -450.0 * scale), 85.0 * scale      # a 60 m rock and its 25 m margin
    grid.mark_circle(centre, band_m)
    planner = make_planner("lsda-apf", grid, PlannerConfig(limits=VesselLimits(20.0, 0.5)))
    east, north, heading, speed = 125.5 * scale, -529.3 * scale, 14.0, 0.0   # as the SITL's record had her
    assert grid.is_occupied(east, north)
    goal = (0.0, -300.0 * scale)
    depth0 = math.hypot(east - centre[0], north - centre[1])
    first = None
    out_at = None
    for k in range(2000):
        move = planner.plan(OwnShip(east, north, heading, speed), goal, 3.0)
        first = first or move
        assert move.mode not in ("stuck", "blocked"), (k, move)
        if move.mode == "arrived":
            break
        east, north, heading, speed = move.target_east_m, move.target_north_m, move.heading_deg, move.speed_mps
        inside = grid.is_occupied(east, north)
        if out_at is None:
            assert math.hypot(east - centre[0], north - centre[1]) >= depth0 - 1e-9   # never deeper in
            out_at = None if inside else k
        else:
            assert not inside, (k, move)       # once out, kept out as any other rock
    else:
        pytest.fail("never arrived")
    assert first.backing_out and "backing out" in first.reason and first.speed_mps == 0.0     # the open water lies astern: turn first
    # out within a half-turn on the spot, the speed-up, and the way to the centre of a free
    # cell past the band's edge at half speed
    bound_s = 180.0 / 20.0 + 3.0 / 0.5 + (band_m - depth0 + 1.5 * cell) / 1.5
    assert out_at is not None and out_at <= bound_s, (out_at, bound_s)


def test_the_local_modes_wish_never_declares_a_trap():
    """While she keeps out of a ship's way the local mode still asks the descent which way it
    would go. Led away from her goal for longer than the stall time, that is no local minimum:
    the wish counts no progress and declares no trap (the descent itself, led away as far, does)."""
    grid = OccupancyGrid(200, 200)
    for wish, trapped in ((True, False), (False, True)):
        planner = make_planner("lsda-apf", grid)
        stall = planner.stall_steps(1.0)
        for k in range(stall + 20):     # sailing south, away from a goal in the north
            planner._global(OwnShip(100.0, 150.0 - k, 180.0, 1.0, float(k)), (100.0, 190.0), 1.0, [], wish=wish)
        assert planner._escaping is trapped
