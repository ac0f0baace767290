"""Seamanship at every scale with default thresholds: the regressions of issue 9."""

import math

import pytest

from usv_guidance.eval.imazu import imazu_scenarios
from usv_guidance.eval.judge import judge_run
from usv_guidance.eval.random_suite import random_scenarios
from usv_guidance.eval.scales import SCALES
from usv_guidance.geometry import wrap_deg_180
from usv_guidance.scenario import parse_scenario
from usv_guidance.sim.world import simulate
from usv_guidance.timing import derive_timing


def test_timing_is_derived_from_the_vessel_and_scales_with_it():
    ship = derive_timing(926.0, 5.0, 3.0, ring_m=150.0)
    usv = derive_timing(30.0, 2.0, 15.0, ring_m=7.5)
    assert ship.horizon_s == pytest.approx(3 * (20.0 + 926.0 / 5.0))
    assert usv.horizon_s == pytest.approx(3 * (4.0 + 15.0))
    for t in (ship, usv):
        assert t.rule17_must_s < t.rule17_may_s < t.horizon_s
    # an override is honoured, and Rule 17 keeps its proportion to it
    short = derive_timing(30.0, 2.0, 15.0, ring_m=7.5, horizon_s=30.0)
    assert short.horizon_s == 30.0 and short.rule17_may_s == pytest.approx(20.0)


def two_ships(scale, second: str, second_heading: float, offset=(0.0, 0.0)):
    """The own ship north from (0, -6 NM); a second LSDA-APF vessel meeting her at (0, 0)."""
    nm, v = scale.nm_m, scale.own_speed_mps
    lim = {"max_turn_rate_deg_s": scale.max_turn_rate_deg_s, "max_accel_mps2": scale.max_accel_mps2}
    rad = math.radians(second_heading)
    speed = 0.5 * v if second == "slow" else v
    t_meet = 6 * nm / v
    start = [offset[0] - speed * t_meet * math.sin(rad), offset[1] - speed * t_meet * math.cos(rad)]
    goal = [start[0] + 2 * speed * t_meet * math.sin(rad), start[1] + 2 * speed * t_meet * math.cos(rad)]
    half = 8.0 * nm
    return parse_scenario({
        "name": f"{scale.name}-{second}", "dt_s": scale.dt_s, "max_time_s": 6 * 12 * nm / v,
        "safe_distance_m": 0.5 * nm, "collision_distance_m": 0.1 * nm,
        "grid": {"cell_size_m": scale.cell_size_m, "width": int(2 * half / scale.cell_size_m),
                 "height": int(2 * half / scale.cell_size_m), "origin_m": [-half, -half]},
        "vessel": [{"name": "A", "start_m": [0.0, -6 * nm], "goal_m": [0.0, 6 * nm], "speed_mps": v, "heading_deg": 0.0,
                    "guidance": "lsda-apf", **lim},
                   {"name": "B", "start_m": start, "goal_m": goal, "speed_mps": speed, "heading_deg": second_heading,
                    "guidance": "lsda-apf", **lim}]})


@pytest.mark.parametrize("scale", ["ship", "usv", "model"])
@pytest.mark.parametrize("kind,heading", [("head-on", 180.0), ("crossing", 270.0), ("slow", 0.0)],
                         ids=["head-on", "crossing", "overtaking"])
def test_two_cooperating_vessels_never_mirror_each_other(scale, kind, heading):
    sc = SCALES[scale]
    offset = (0.0, 1.0 * sc.nm_m) if kind == "slow" else (0.0, 0.0)   # the slow one is ahead of the meeting
    scn = two_ships(sc, kind, heading, offset)
    r = simulate(scn)
    assert r.collisions == 0 and r.all_reached_goal
    assert r.min_separation_m >= scn.safe_distance_m, r.min_separation_m


@pytest.mark.parametrize("case", [13, 16])
def test_imazu_stand_on_cases_at_usv_scale_use_rule_17_and_stay_clear(case):
    spec = imazu_scenarios(SCALES["usv"])[case - 1]
    scn = parse_scenario(spec)
    r = simulate(scn)
    own = r.vessel("OWN")
    assert own.arrived and r.collisions == 0
    assert own.min_separation_m >= scn.safe_distance_m
    stages = [e["action"] for e in own.encounters if e["event"] == "rule17"]
    assert stages and all(a.startswith("rule 17") for a in stages)
    verdicts = judge_run(r.to_json(), scn)["OWN"]
    assert verdicts and all(v.rules["safe distance"][0] for v in verdicts)


def test_rule_13d_a_slow_ship_ahead_stays_an_overtaking_encounter():
    """The geometry of random-7-0302: one slow ship ahead. The own ship overtakes her and is
    never made a crossing vessel by its own turn back to the goal, and it arrives."""
    v = 5.0
    scn = parse_scenario({
        "name": "slow-ahead", "dt_s": 10.0, "max_time_s": 8000.0, "safe_distance_m": 926.0,
        "collision_distance_m": 185.0,
        "grid": {"cell_size_m": 100.0, "width": 260, "height": 260, "origin_m": [-13000.0, -13000.0]},
        "vessel": [{"name": "OWN", "start_m": [0.0, -4500.0], "goal_m": [0.0, 4500.0], "speed_mps": v,
                    "heading_deg": 0.0, "max_turn_rate_deg_s": 3.0, "max_accel_mps2": 0.1},
                   {"name": "SLOW", "start_m": [40.0, -2500.0], "heading_deg": 2.0, "speed_mps": 0.45 * v,
                    "guidance": "straight"}]})
    r = simulate(scn)
    own = r.vessel("OWN")
    assert own.arrived and r.collisions == 0
    kinds = {e["type"] for e in own.encounters if e["other"] == "SLOW"}
    assert kinds == {"overtaking"}
    assert own.min_separation_m >= scn.safe_distance_m


@pytest.mark.parametrize("scale", ["ship", "usv", "model"])
def test_a_ship_passing_over_the_goal_is_let_by_before_arriving(scale):
    sc = SCALES[scale]
    nm, v = sc.nm_m, sc.own_speed_mps
    t_goal = 3 * nm / v        # the own ship would be at the goal then; the ship crosses it later
    crossing = 1.2 * t_goal
    ship_v = v
    half = 6.0 * nm
    scn = parse_scenario({
        "name": "over-the-goal", "dt_s": sc.dt_s, "max_time_s": 20 * nm / v, "safe_distance_m": 0.5 * nm,
        "collision_distance_m": 0.1 * nm,
        "grid": {"cell_size_m": sc.cell_size_m, "width": int(2 * half / sc.cell_size_m),
                 "height": int(2 * half / sc.cell_size_m), "origin_m": [-half, -half]},
        "vessel": [{"name": "OWN", "start_m": [0.0, -3 * nm], "goal_m": [0.0, 0.0], "speed_mps": v, "heading_deg": 0.0,
                    "max_turn_rate_deg_s": sc.max_turn_rate_deg_s, "max_accel_mps2": sc.max_accel_mps2},
                   {"name": "SHIP", "start_m": [-ship_v * crossing, 0.0], "heading_deg": 90.0, "speed_mps": ship_v,
                    "guidance": "straight"}]})
    r = simulate(scn)
    own = r.vessel("OWN")
    assert own.arrived and not own.collided
    assert own.min_separation_m >= scn.safe_distance_m, own.min_separation_m


@pytest.mark.parametrize("scale", ["ship", "usv", "model"])
def test_imazu_22_at_every_scale_with_default_thresholds(scale):
    """Issue 9's first acceptance line: no collision, nobody under the safe distance, all 22
    arrive, and the independent judge finds at least 95 % of the meetings compliant."""
    from usv_guidance.eval.report import rows_of, summary
    from usv_guidance.eval.runner import run_suite

    specs = imazu_scenarios(SCALES[scale])
    assert all("lookahead_s" not in s and "planner" not in s for s in specs)   # the defaults are tested
    s = summary(rows_of(run_suite(specs, workers=2)))
    assert s["runs"] == 22 and s["collisions"] == 0 and s["near_misses"] == 0 and s["reached_goal"] == 22
    assert s["encounters"] >= 22 and s["compliant"] >= 0.95 * s["encounters"], s["by_rule"]


def overtaken_at_close_quarters(scale):
    """The geometry of random-1-0305 (model scale), in units of the safe distance: a ship that
    does not give way comes up from 1.9 m astern at 1.55 x the own speed, aimed at her."""
    sc = SCALES[scale]
    m, v = 0.5 * sc.nm_m, sc.own_speed_mps
    half = 12.0 * m
    lim = {"max_turn_rate_deg_s": sc.max_turn_rate_deg_s, "max_accel_mps2": sc.max_accel_mps2}
    return parse_scenario({
        "name": f"{scale}-overtaken-close", "dt_s": sc.dt_s, "max_time_s": 30 * m / v, "safe_distance_m": m,
        "collision_distance_m": 0.2 * m,
        "grid": {"cell_size_m": sc.cell_size_m, "width": int(2 * half / sc.cell_size_m),
                 "height": int(2 * half / sc.cell_size_m), "origin_m": [-half, -half]},
        "vessel": [{"name": "OWN", "start_m": [0.0, -5 * m], "goal_m": [0.0, 5 * m], "speed_mps": v,
                    "heading_deg": 0.0, **lim},
                   {"name": "FAST", "start_m": [0.17 * m, -6.88 * m], "heading_deg": 357.6, "speed_mps": 1.55 * v,
                    "guidance": "straight"}]})


@pytest.mark.parametrize("scale", ["ship", "usv", "model"])
def test_overtaken_by_a_ship_that_does_not_give_way_acts_at_the_measured_last_moment(scale):
    """Rule 17(b) by the hull's own ability: the time thresholds come too late for a ship
    closing slowly from astern (turning away makes her close faster). The own ship acts
    while its best alteration can still open m, and passes at least m off."""
    scn = overtaken_at_close_quarters(scale)
    r = simulate(scn)
    own = r.vessel("OWN")
    assert own.arrived and r.collisions == 0
    assert own.min_separation_m >= scn.safe_distance_m, own.min_separation_m
    must = [e for e in own.encounters if e["event"] == "rule17" and "(b)" in e["action"]]
    assert must and must[0]["t_s"] <= 2 * scn.dt_s     # from the first steps: there is no time to wait
    (verdict,) = judge_run(r.to_json(), scn)["OWN"]
    assert verdict.compliant, verdict.detail


@pytest.mark.parametrize("scale", ["ship", "usv", "model"])
def test_a_vessel_found_inside_the_safe_distance_opens_it_at_once(scale):
    """A ship half the safe distance off the beam, converging at 10 deg (she appeared there, or
    both got there by a mistake): every manoeuvre's closest approach is the present range, so
    only the intrusion tells them apart -- the own ship must open the range within one horizon,
    not sail on beside her."""
    sc = SCALES[scale]
    m, v = 0.5 * sc.nm_m, sc.own_speed_mps
    half = 12.0 * m
    scn = parse_scenario({
        "name": f"{scale}-alongside", "dt_s": sc.dt_s, "max_time_s": 40 * m / v, "safe_distance_m": m,
        "collision_distance_m": 0.2 * m,
        "grid": {"cell_size_m": sc.cell_size_m, "width": int(2 * half / sc.cell_size_m),
                 "height": int(2 * half / sc.cell_size_m), "origin_m": [-half, -half]},
        "vessel": [{"name": "OWN", "start_m": [0.0, -8 * m], "goal_m": [0.0, 8 * m], "speed_mps": v,
                    "heading_deg": 0.0, "max_turn_rate_deg_s": sc.max_turn_rate_deg_s,
                    "max_accel_mps2": sc.max_accel_mps2},
                   {"name": "BESIDE", "start_m": [0.5 * m, -8 * m], "heading_deg": 350.0, "speed_mps": v,
                    "guidance": "straight"}]})
    r = simulate(scn)
    own = r.vessel("OWN")
    assert own.arrived and r.collisions == 0
    t_m = derive_timing(m, v, sc.max_turn_rate_deg_s, ring_m=sc.cell_size_m).manoeuvre_s
    late = [row for row in own.track if row[0] >= 3 * t_m]     # within one horizon
    other = {round(row[0], 6): row for row in r.vessel("BESIDE").track}
    assert all(math.hypot(row[1] - other[round(row[0], 6)][1], row[2] - other[round(row[0], 6)][2]) >= m
               for row in late if round(row[0], 6) in other)


def head_on_with_a_waypoint_to_port(scale):
    """The geometry of random-1-0027 (ship scale), in units of the safe distance: a ship met
    nearly head-on, fine on the port bow. After altering to starboard, the course back to the
    waypoint lies to port of the course she started the meeting on."""
    sc = SCALES[scale]
    m, v = 0.5 * sc.nm_m, sc.own_speed_mps
    half = 14.0 * m
    lim = {"max_turn_rate_deg_s": sc.max_turn_rate_deg_s, "max_accel_mps2": sc.max_accel_mps2}
    return parse_scenario({
        "name": f"{scale}-head-on-waypoint-to-port", "dt_s": sc.dt_s, "max_time_s": 40 * m / v,
        "safe_distance_m": m, "collision_distance_m": 0.2 * m,
        "grid": {"cell_size_m": sc.cell_size_m, "width": int(2 * half / sc.cell_size_m),
                 "height": int(2 * half / sc.cell_size_m), "origin_m": [-half, -half]},
        "vessel": [{"name": "OWN", "start_m": [0.0, -4.86 * m], "goal_m": [0.0, 4.86 * m], "speed_mps": v,
                    "heading_deg": 0.0, **lim},
                   {"name": "REC", "start_m": [-0.683 * m, 8.2 * m], "heading_deg": 173.4, "speed_mps": 0.866 * v,
                    "guidance": "straight"}]})


@pytest.mark.parametrize("scale", ["ship", "usv", "model"])
def test_a_head_on_give_way_vessel_keeps_to_starboard_until_the_other_is_past(scale):
    """Rules 14 and 8(d): she alters to starboard and does not come back to port across the
    passing. Once the closest approach has passed, a course to port that would bring her back
    toward the other ship still keeps the side rule: no zigzag to port at the passing."""
    scn = head_on_with_a_waypoint_to_port(scale)
    r = simulate(scn)
    own = r.vessel("OWN")
    assert own.arrived and r.collisions == 0
    assert own.min_separation_m >= scn.safe_distance_m
    (verdict,) = judge_run(r.to_json(), scn)["OWN"]
    assert verdict.type == "head-on" and verdict.compliant, verdict.detail
    # once the range has begun to open, she never turns back so that it closes again
    other = r.vessel("REC").track
    rng = [math.hypot(a[1] - b[1], a[2] - b[2]) for a, b in zip(own.track, other)]
    k = min(range(len(rng)), key=rng.__getitem__)
    first_open = next(i for i in range(1, len(rng)) if rng[i] > rng[i - 1])
    assert k == first_open - 1, f"the range closed again after opening at {own.track[first_open][0]:.0f} s"


def course_reversals(track, within_s: float, min_deg: float = 5.0) -> int:
    """How many times the course alters one way and then back the other way within ``within_s``."""
    turns = []   # (t, sign) of every alteration of at least min_deg between samples
    for a, b in zip(track, track[1:]):
        d = wrap_deg_180(b[3] - a[3])
        if abs(d) >= min_deg:
            turns.append((b[0], 1 if d > 0 else -1))
    return sum(1 for (t0, s0), (t1, s1) in zip(turns, turns[1:]) if s0 != s1 and t1 - t0 <= within_s)


def test_random_1_0202_a_give_way_duty_and_a_stand_on_course_do_not_alternate():
    """random-1-0202 (ship scale): just past her closest approach with a crossing ship she gave
    way to, the own ship stands on for a third whose meeting began on the course back to the
    waypoint, 20 deg to port. Taking up that course re-closes the first ship to port, and
    leaving it frees the stand-on course again: she alternated between the two every step
    (338.5, 8.5, 338.5 ... deg). A stand-on course that breaks a give-way duty is not kept."""
    spec = random_scenarios(203, seed=1, obstacles=True, scale=SCALES["ship"])[202]
    scn = parse_scenario(spec, source=spec["name"])
    r = simulate(scn)
    own = r.vessel("OWN")
    assert own.arrived and r.collisions == 0
    t_m = derive_timing(scn.safe_distance_m, 5.0, 3.0, ring_m=scn.grid.cell_size_m).manoeuvre_s
    t2 = {round(row[0], 6): row for row in r.vessel("T2").track}
    near = [row for row in own.track if round(row[0], 6) in t2
            and math.hypot(row[1] - t2[round(row[0], 6)][1], row[2] - t2[round(row[0], 6)][2]) < 1.5 * scn.safe_distance_m]
    # at most one alteration and return while she is near the ship she gave way to (there were 6)
    assert course_reversals(near, t_m) <= 1
    assert all(v.compliant for v in judge_run(r.to_json(), scn)["OWN"])


@pytest.mark.parametrize("index,vessel", [(473, "T3"), (965, "T1")])
def test_usv_stand_on_vessels_in_dense_traffic_reach_their_goals(index, vessel):
    """Two cooperating vessels at usv scale that stand on for several ships at once.
    random-1-0473 T3 stood on for a slow ship on her port quarter that never gave way and
    sailed on 100 m past her goal: a stand-on course that has passed abeam of the waypoint
    is no longer kept (she has arrived). random-1-0965 T1, already acting under Rule 17 for
    three converging ships, was bound to the heading she swept through when a fourth meeting
    began, and ran north with them until her time was up: an action Rule 17 allows for one
    meeting is allowed for all."""
    spec = random_scenarios(index + 1, seed=1, obstacles=True, scale=SCALES["usv"])[index]
    scn = parse_scenario(spec, source=spec["name"])
    r = simulate(scn)
    run = r.vessel(vessel)
    assert run.arrived and r.collisions == 0
    assert run.min_separation_m >= scn.safe_distance_m


def test_a_boat_whose_chosen_course_clips_a_rock_takes_the_next_one_not_a_stop():
    """usv random-2-0247: stopped 0.1 m from an islet's cell in a channel, the helm's choice
    (315 deg) clipped the rock on its first metre, which the prediction's samples (half a
    cell apart) did not see; the boat held still, and then every step alternated between that
    course and a stop, for 280 s until her time ran out. The next cheapest course that can be
    flown is taken instead."""
    spec = random_scenarios(248, seed=2, obstacles=True, scale=SCALES["usv"])[247]
    scn = parse_scenario(spec, source=spec["name"])
    r = simulate(scn)
    own = r.vessel("OWN")
    assert own.arrived and r.collisions == 0 and not own.grounded
    assert own.min_separation_m >= scn.safe_distance_m


def random_run(scale: str, seed: int, index: int):
    spec = random_scenarios(index + 1, seed=seed, obstacles=True, scale=SCALES[scale])[index]
    scn = parse_scenario(spec, source=spec["name"])
    return scn, simulate(scn)


def test_past_the_ship_she_overtook_a_boat_takes_the_course_astern_of_her_to_her_goal():
    """usv random-2-0960: the own ship overtook a slow ship, lay stopped near her goal while
    the ship came up and crossed it, and then would not take the course to port, astern of
    the ship, back to the goal: the overtaking side preference still counted from the course
    of the meeting's start, 300 s before. She waited and wandered until her time ran out."""
    scn, r = random_run("usv", 2, 960)
    own = r.vessel("OWN")
    assert own.arrived and r.collisions == 0
    assert own.min_separation_m >= scn.safe_distance_m


def test_a_ship_lying_stopped_at_her_goal_is_sailed_round_not_waited_for():
    """usv random-2-0659: T2 (cooperating) came to rest 37 m from T1, which lay stopped at her
    own goal on T2's way; near her goal T2 scored every detour (a single course over the
    horizon) as sailing away, and waited for a ship that would never move."""
    scn, r = random_run("usv", 2, 659)
    t2 = r.vessel("T2")
    assert t2.arrived and r.collisions == 0
    assert min(v.min_separation_m for v in r.vessels) >= scn.safe_distance_m


def test_a_stand_on_vessel_turning_away_from_a_ship_on_her_quarter_does_not_turn_back_across_her():
    """model random-2-0449: overtaken by a ship on her starboard quarter, the own ship turned
    away to port under Rule 17(b); the ship then bore on her port quarter, and Rule 17(c)
    (no port turn for a vessel on her own port side), judged from the present bearing, sent
    her back to starboard across the ship's bow: 315 -> 150 -> 45 deg, 2.6 m at a 3 m safe
    distance. The side is the one the ship bore on when the meeting began."""
    scn, r = random_run("model", 2, 449)
    own = r.vessel("OWN")
    assert own.arrived and r.collisions == 0
    assert own.min_separation_m >= scn.safe_distance_m
    i, j = r.vessels.index(own), r.vessels.index(r.vessel("T1"))
    t_cpa = r.closest[(min(i, j), max(i, j))][1]
    heads = [row[3] for row in own.track if row[0] <= t_cpa]   # until the ship has passed her
    swings = [b - a for a, b in zip(heads, heads[1:]) if abs((b - a + 180.0) % 360.0 - 180.0) > 60.0]
    assert not swings, heads


def stand_on_for_a_ship_that_never_gives_way(scale):
    """The geometry of random-3-0065, in units of the safe distance m and the own speed v: a
    ship crossing from port at 0.97 v on 63.5 deg, aimed at the own ship, never gives way."""
    sc = SCALES[scale]
    m, v = 0.5 * sc.nm_m, sc.own_speed_mps
    half = 14.0 * m
    lim = {"max_turn_rate_deg_s": sc.max_turn_rate_deg_s, "max_accel_mps2": sc.max_accel_mps2}
    start, goal = [0.0, -4.86 * m], [0.0, 4.86 * m]
    return parse_scenario({
        "name": f"{scale}-stand-on-not-given-way", "dt_s": sc.dt_s, "max_time_s": 3 * 9.72 * m / v,
        "safe_distance_m": m, "collision_distance_m": 0.2 * m,
        "grid": {"cell_size_m": sc.cell_size_m, "width": int(2 * half / sc.cell_size_m),
                 "height": int(2 * half / sc.cell_size_m), "origin_m": [-half, -half]},
        "vessel": [{"name": "OWN", "start_m": start, "goal_m": goal, "speed_mps": v, "heading_deg": 0.0, **lim},
                   {"name": "T1", "start_m": [-3.81 * m, -2.41 * m], "heading_deg": 63.5, "speed_mps": 0.97 * v,
                    "guidance": "straight"}]})


@pytest.mark.parametrize("scale", ["ship", "usv", "model"])
def test_a_stand_on_vessel_freed_by_rule_17_goes_back_astern_of_the_other_not_alongside(scale):
    """random-3-0065 (usv and ship scale): freed by Rule 17(b), the own ship turned away to
    starboard just enough to clear m and then ran alongside the crossing ship on a
    near-parallel course, her goal beyond the ship's track, for 375 m of a 291 m passage
    (3.3 times her straight passage time). Each candidate's way back to the waypoint after
    the horizon now counts (``behaviours.way_back``): she turns away boldly, lets the ship
    cross ahead and goes back astern of her."""
    scn = stand_on_for_a_ship_that_never_gives_way(scale)
    r = simulate(scn)
    own = r.vessel("OWN")
    assert own.arrived and r.collisions == 0
    assert own.min_separation_m >= scn.safe_distance_m, own.min_separation_m
    straight_s = 9.72 * scn.safe_distance_m / SCALES[scale].own_speed_mps
    assert own.time_s <= 1.6 * straight_s, (own.time_s, straight_s)
    assert all(v.compliant for v in judge_run(r.to_json(), scn)["OWN"])


@pytest.mark.parametrize("scale", ["usv", "ship"])
def test_random_3_0065_the_stand_on_vessel_arrives_without_running_alongside(scale):
    scn, r = random_run(scale, 3, 65)
    own = r.vessel("OWN")
    assert own.arrived and r.collisions == 0
    assert own.min_separation_m >= scn.safe_distance_m
    assert own.time_s <= 1.6 * 2 * abs(scn.vessels[0].start_m[1]) / scn.vessels[0].speed_mps, own.time_s


def test_usv_random_1_0743_an_acting_stand_on_vessel_does_not_alternate_past_the_other():
    """usv random-1-0743: acting under Rule 17(b) for a ship on her port side, past the
    closest approach and running ahead of her, the own ship turned back to port for her
    goal; half-way through the turn the ship was closing again, Rule 17(c) returned and
    turned her away, the range opened, and so on every step (194 reversals of the turn in
    her track, 150 s alongside) until her time ran out. Rule 17(c) now holds past the closest
    approach on the candidates that would close the range again, as Rules 14/15 do."""
    scn, r = random_run("usv", 1, 743)
    own = r.vessel("OWN")
    assert own.arrived and r.collisions == 0
    assert own.min_separation_m >= scn.safe_distance_m
    turns = [(b - a + 180.0) % 360.0 - 180.0 for a, b in zip([x[3] for x in own.track], [x[3] for x in own.track[1:]])]
    turns = [x for x in turns if abs(x) > 1e-6]
    reversals = sum(1 for a, b in zip(turns, turns[1:]) if a * b < 0)
    assert reversals <= 30, reversals


def test_usv_random_1_0890_a_meeting_that_ended_during_another_is_kept_clear_of_on_the_way_back():
    """usv random-1-0890 (the README's random suite): her overtaking of a slow ship (T2) ended
    while she was standing on for a crossing one (T3), on a local step. Only meetings that
    ended on a global step were remembered as just passed, so once T3 was clear the descent
    took courses 13 m and then 26 m from T2 for 50 s (the book's closed meeting re-opens only
    on the way back to the waypoint, which was clear), and she came within 29.8 m of it. The
    just-passed ships are now the encounter book's closed meetings: no course of the descent
    brings one of them under m."""
    from usv_guidance.encounters import target_geometry
    from usv_guidance.planners import lsda_apf
    from usv_guidance.messages import OwnShip

    spec = random_scenarios(891, seed=1, scale=SCALES["usv"])[890]
    scn = parse_scenario(spec, source=spec["name"])
    m = scn.safe_distance_m
    plan, descended_near = lsda_apf.LsdaApf.plan, []

    def watched(self, own, goal_m, cruise_speed_mps, targets=()):
        move = plan(self, own, goal_m, cruise_speed_mps, targets)
        if move.mode == "global":
            sailed = OwnShip(own.east_m, own.north_m, move.heading_deg, move.speed_mps, own.t_s)
            for t in targets:
                if t.target_id in self.book.closed:
                    g = target_geometry(sailed, t)
                    if g.tcpa_s > 0 and g.cpa_m < m:
                        descended_near.append((own.t_s, t.target_id, round(move.heading_deg, 1), round(g.cpa_m, 1)))
        return move

    lsda_apf.LsdaApf.plan = watched
    try:
        r = simulate(scn)
    finally:
        lsda_apf.LsdaApf.plan = plan
    own = r.vessel("OWN")
    assert own.arrived and r.collisions == 0
    assert descended_near == []
    assert own.min_separation_m >= m, own.min_separation_m


def test_usv_random_2_0018_a_boat_commanded_about_turns_about():
    """usv random-2-0018: commanded to reverse her course (240 deg from 60), she was predicted
    to turn to starboard and flown to port; from 45 the reversal (210) was to starboard
    again, and she alternated between 45 and 60 deg for 250 s, away from her goal, until her
    time ran out. Hull and prediction now turn a reversal the same way (``geometry.turn_deg``)."""
    scn, r = random_run("usv", 2, 18)
    own = r.vessel("OWN")
    assert own.arrived and r.collisions == 0
    assert own.min_separation_m >= scn.safe_distance_m


def test_usv_random_2_0659_a_boat_goes_round_a_vessel_lying_stopped_near_her_goal():
    """usv random-2-0659: a cooperating vessel (T2) bound past another that had reached her
    goal and lay stopped there stopped 36 m short of her and waited, for ever: within the
    horizon's reach of the goal the way back was not counted, and a stop cost less than
    going round. Waiting for a vessel lying stopped opens nothing, and now costs what it
    does everywhere else (``behaviours.way_back``)."""
    scn, r = random_run("usv", 2, 659)
    t2 = r.vessel("T2")
    assert t2.arrived and r.collisions == 0
    assert t2.min_separation_m >= scn.safe_distance_m


def test_ship_random_2_0049_inside_the_safe_distance_she_opens_the_range_not_runs_beside_her():
    """ship random-2-0049: a crossing ship on her port side came inside m (914 m for 926) as
    the own ship went back for her goal; every candidate then passed under m, and the one
    that ran beside the ship at 5 m/s, closing to 780 m by the horizon's end, looked cheaper
    than letting the range open at once -- its closest approach came "later" and was
    discounted for it. She ran beside her for 2000 s and never arrived. Inside m the breach
    is now (``safety``): she opens the range from where she entered it, and arrives."""
    import numpy as np

    scn, r = random_run("ship", 2, 49)
    own = r.vessel("OWN")
    assert own.arrived and r.collisions == 0
    a, b = np.asarray(own.track), np.asarray(r.vessel("T1").track)
    n = min(len(a), len(b))
    rng = np.hypot(a[:n, 1] - b[:n, 1], a[:n, 2] - b[:n, 2])
    inside = np.flatnonzero(rng < scn.safe_distance_m)
    if len(inside):   # once inside, never closer than where she came in (a hundredth of m to spare)
        assert rng[inside[0]:].min() >= rng[inside[0]] - 0.01 * scn.safe_distance_m, (rng[inside[0]], rng.min())


def _overtaken(fast_start_north_m: float):
    """A 2 m/s USV sailing 600 m north, and a faster ship (3.2 m/s, straight) on her own track
    astern that catches her up -- mid-passage, or near her goal."""
    own = {"name": "OWN", "start_m": [0.0, -300.0], "goal_m": [0.0, 300.0], "speed_mps": 2.0, "heading_deg": 0.0,
           "max_turn_rate_deg_s": 15.0, "max_accel_mps2": 0.5}
    fast = {"name": "FAST", "start_m": [0.0, fast_start_north_m], "heading_deg": 0.0, "speed_mps": 3.2,
            "guidance": "straight"}
    return simulate(parse_scenario({
        "name": "overtaken-on-her-track", "dt_s": 1.0, "max_time_s": 900.0, "safe_distance_m": 30.0,
        "collision_distance_m": 6.0, "vessel": [own, fast],
        "grid": {"cell_size_m": 5.0, "width": 240, "height": 240, "origin_m": [-600.0, -600.0]}}))


@pytest.mark.parametrize("fast_start_north_m", [-420.0, -624.0])
def test_overtaken_on_her_own_track_she_lets_it_pass_and_arrives_without_a_detour(fast_start_north_m):
    """Issue 29: a faster ship overtaking along her own track (it catches her at mid-passage,
    or some 60 m short of her goal): she keeps out of its way without a detour -- never under
    m, within 1.5 x her straight passage, her path at most 10 % longer than the straight line."""
    result = _overtaken(fast_start_north_m)
    own = result.vessel("OWN")
    path = sum(math.dist(a[1:3], b[1:3]) for a, b in zip(own.track, own.track[1:]))
    assert own.arrived and not own.collided
    assert result.min_separation_m > 30.0
    assert own.time_s <= 1.5 * 600.0 / 2.0
    assert path <= 1.1 * 600.0
    assert any(e["type"] == "overtaken" and e["event"] == "start" for e in own.encounters)


def _overtaken_with_a_ship_ahead(scale: str, lane_m_per_m: float, catch_fraction: float = 0.3):
    """Issue 29 (trafficgen 10, 25, 50): the own ship sails 40 m north at her speed v; a faster
    ship (1.6 v, straight, never giving way) comes up from astern 0.2 m on her starboard
    quarter, and a ship on the reciprocal course meets her ``lane_m_per_m`` x m to port -- a
    port-to-port passing clear of m -- at the moment the overtaker catches her up, after
    ``catch_fraction`` of her passage."""
    sc = SCALES[scale]
    m, v = 0.5 * sc.nm_m, sc.own_speed_mps
    half, vf = 20.0 * m, 1.6 * sc.own_speed_mps
    t_catch = catch_fraction * 2 * half / v
    n_meet = -half + v * t_catch
    return parse_scenario({
        "name": "overtaken-with-a-ship-ahead", "dt_s": sc.dt_s, "max_time_s": 6 * half / v, "safe_distance_m": m,
        "collision_distance_m": 0.2 * m,
        "grid": {"cell_size_m": sc.cell_size_m, "width": int(3 * half / sc.cell_size_m),
                 "height": int(3 * half / sc.cell_size_m), "origin_m": [-1.5 * half, -1.5 * half]},
        "vessel": [{"name": "OWN", "start_m": [0.0, -half], "goal_m": [0.0, half], "speed_mps": v, "heading_deg": 0.0,
                    "max_turn_rate_deg_s": sc.max_turn_rate_deg_s, "max_accel_mps2": sc.max_accel_mps2},
                   {"name": "FAST", "start_m": [0.2 * m, -half - (vf - v) * t_catch], "heading_deg": 0.0,
                    "speed_mps": vf, "guidance": "straight"},
                   {"name": "AHEAD", "start_m": [-lane_m_per_m * m, n_meet + v * t_catch], "heading_deg": 180.0,
                    "speed_mps": v, "guidance": "straight"}]})


def _least_gap_to_lane_m(own, other) -> float:
    """The least distance from her to the other's track ahead of the other, at each moment."""
    best = math.inf
    for a, b in zip(own.track, other.track):
        dx, dy = a[1] - b[1], a[2] - b[2]
        rad = math.radians(b[3])
        if dx * math.sin(rad) + dy * math.cos(rad) > 0:
            best = min(best, abs(dx * math.cos(rad) - dy * math.sin(rad)))
    return best


@pytest.mark.parametrize("scale", ["ship", "usv", "model"])
@pytest.mark.parametrize("lane_m_per_m", [1.5, 2.5, 4.0])
@pytest.mark.parametrize("catch_fraction", [0.3, 0.5])
def test_overtaken_with_a_ship_meeting_her_ahead_she_keeps_clear_of_both_and_arrives(scale, lane_m_per_m, catch_fraction):
    """Freed by Rule 17(b) from an overtaker that does not give way, with a third ship coming
    the other way: clear of m from both, and no detour (within 1.5 x her straight passage)."""
    scn = _overtaken_with_a_ship_ahead(scale, lane_m_per_m, catch_fraction)
    result = simulate(scn)
    own = result.vessel("OWN")
    m, v = scn.safe_distance_m, SCALES[scale].own_speed_mps
    assert own.arrived and not own.collided
    assert result.min_separation_m >= m, result.min_separation_m / m
    assert own.time_s <= 1.5 * 40.0 * m / v


@pytest.mark.parametrize("scale, catch_fraction", [
    ("ship", 0.3), ("ship", 0.5), ("usv", 0.3), ("usv", 0.5), ("model", 0.3),
    pytest.param("model", 0.5, marks=pytest.mark.xfail(
        strict=True, reason="issue 29 deliver 4, open: at model scale she comes 0.97 m from the meeting ship's "
                            "track ahead of it (a lane cost at Rule 15's weight made it 1.48 m, but brought her under "
                            "m of the overtaker where the two lanes leave no room; not kept)")),
])
def test_overtaken_with_a_ship_meeting_her_ahead_she_does_not_turn_into_its_lane(scale, catch_fraction):
    """Issue 29's acceptance: overtaken by a faster ship with a head-on ship ahead, no port turn
    into its lane -- she never comes within m of the meeting ship's track ahead of it. Where
    there is room for it: 2.5 m between the meeting ship's track and hers, 2.7 m to the
    overtaker's. With 1.5 m (1.7 m in all) the two lanes of m leave no water between them;
    there she turns to port 0.3-0.44 m from the meeting ship's track, clear of both ships
    themselves (the test above), which is the best that geometry allows."""
    scn = _overtaken_with_a_ship_ahead(scale, 2.5, catch_fraction)
    result = simulate(scn)
    gap = _least_gap_to_lane_m(result.vessel("OWN"), result.vessel("AHEAD"))
    assert gap >= scn.safe_distance_m, gap / scn.safe_distance_m


def test_an_alteration_is_held_for_one_manoeuvre_time_unless_the_situation_changes():
    """Steadiness's hold on its own: an alteration (a command 10 deg or more off the last) is
    recorded with its side; for one manoeuvre time a candidate that turns back the other way by
    10 deg or more costs W_HOLD, one that goes on or steadies does not; any encounter event, a
    vessel near her that turned 10 deg or more, stopped or is new, or the manoeuvre time run
    out frees her."""
    from types import SimpleNamespace

    import numpy as np

    from usv_guidance.behaviours.steadiness import Alteration, Steadiness
    from usv_guidance.traffic import Traffic
    from usv_guidance.messages import Target

    cruise = 5.0
    ships = Traffic.of([Target("A", 0.0, 900.0, 180.0, 4.0), Target("B", 500.0, 0.0, 0.0, 0.0)])
    assert Alteration.of(0.0, None, 45.0, ships, cruise) is None           # nothing commanded before
    assert Alteration.of(0.0, 40.0, 45.0, ships, cruise) is None           # 5 deg: no alteration
    alt = Alteration.of(100.0, 0.0, 45.0, ships, cruise)
    assert alt.side == 1 and alt.courses_deg == {"A": 180.0, "B": None}
    assert Alteration.of(100.0, 10.0, 350.0, ships, cruise).side == -1
    assert alt.holds(150.0, 120.0, ships, [], cruise) == 1
    assert alt.holds(220.0, 120.0, ships, [], cruise) == 0                 # a manoeuvre time on
    assert alt.holds(150.0, 120.0, ships, ["an event"], cruise) == 0
    turned = Traffic.of([Target("A", 0.0, 900.0, 195.0, 4.0), Target("B", 500.0, 0.0, 0.0, 0.0)])
    assert alt.holds(150.0, 120.0, turned, [], cruise) == 0
    assert alt.holds(150.0, 120.0, Traffic.of([Target("A", 0.0, 900.0, 185.0, 4.0)]), [], cruise) == 1
    stopped = Traffic.of([Target("A", 0.0, 900.0, 180.0, 0.1)])
    assert alt.holds(150.0, 120.0, stopped, [], cruise) == 0
    new = Traffic.of([Target("A", 0.0, 900.0, 180.0, 4.0), Target("C", 0.0, -900.0, 0.0, 4.0)])
    assert alt.holds(150.0, 120.0, new, [], cruise) == 0

    rule = Steadiness()
    cand = SimpleNamespace(headings_deg=np.array([45.0, 30.0, 40.0, 60.0, 0.0]), speed_factors=np.ones(5))
    own = SimpleNamespace(heading_deg=45.0)
    held = SimpleNamespace(own=own, cand=cand, previous=(45.0, 1.0), held_side=1)
    free = SimpleNamespace(own=own, cand=cand, previous=(45.0, 1.0), held_side=0)
    extra = rule.cost(held) - rule.cost(free)
    assert list(extra) == [0.0, rule.W_HOLD, 0.0, 0.0, rule.W_HOLD]     # back 15 and 45 deg to port
    held_port = SimpleNamespace(own=own, cand=cand, previous=(45.0, 1.0), held_side=-1)
    assert list(rule.cost(held_port) - rule.cost(free)) == [0.0, 0.0, 0.0, rule.W_HOLD, 0.0]
    # mid-turn: 45 commanded to starboard, the hull still at 20: 30 cuts the turn short (by the
    # command), 10 turns the hull back, 180 is a turn about to starboard from the hull (none)
    cand = SimpleNamespace(headings_deg=np.array([45.0, 30.0, 10.0, 180.0]), speed_factors=np.ones(4))
    turning = SimpleNamespace(own=SimpleNamespace(heading_deg=20.0), cand=cand, previous=(45.0, 1.0), held_side=1)
    extra = rule.cost(turning) - rule.cost(SimpleNamespace(**{**vars(turning), "held_side": 0}))
    assert list(extra) == [0.0, rule.W_HOLD, rule.W_HOLD, 0.0]
    # after a port alteration (60 -> 0), the hull at 6: a turn about to 180 takes the hull to
    # starboard, back across the turn she made
    cand = SimpleNamespace(headings_deg=np.array([0.0, 180.0, 330.0]), speed_factors=np.ones(3))
    ported = SimpleNamespace(own=SimpleNamespace(heading_deg=6.0), cand=cand, previous=(0.0, 1.0), held_side=-1)
    extra = rule.cost(ported) - rule.cost(SimpleNamespace(**{**vars(ported), "held_side": 0}))
    assert list(extra) == [0.0, rule.W_HOLD, 0.0]


@pytest.mark.parametrize("scale, situation", [("ship", 52), ("ship", 43), ("usv", 43), ("usv", 49)])
def test_trafficgen_alterations_are_held_not_alternated_step_by_step(scale, situation):
    """DNV trafficgen situations where, on 8d85778, the command alternated between two courses
    step after step (ship 52: 45 -> 15 -> 45 deg every 10 s for 20 minutes while she overtook
    two slow ships, 43 commands undoing the last, as the way back of the 15 deg course flipped
    between no wait and most of a horizon with the hull's own heading; ship 43: 29; usv 43 and
    49: 21 and 20). Held, no command undoes the one before, and every ship is passed beyond m.
    (usv 54 still alternates between its stand-on course and a give-way duty: the duty's own
    test flips at risk x m, a knife edge the hold's weight does not outweigh.)"""
    from test_trafficgen import TRAFFICGEN
    from usv_guidance.eval.trafficgen import situation_scenario

    scn = parse_scenario(situation_scenario(TRAFFICGEN / f"traffic_situation_{situation:02d}.json", SCALES[scale]),
                         source=f"traffic_situation_{situation}")
    result = simulate(scn)
    own = result.vessels[0]
    assert own.flip_flops == 0
    assert result.min_separation_m >= scn.safe_distance_m
