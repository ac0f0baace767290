"""The independent COLREGS judge on hand-made tracks: it must tell right from wrong."""

import math

import pytest

from usv_guidance.eval.judge import judge_pair

M = 500.0     # safe distance: a manoeuvre time of 120 s, a horizon of 360 s
V = 5.0       # both ships, m/s
TURN = 3.0    # deg/s


def straight(e, n, heading, speed, t0, t1, dt=10.0):
    rows, t = [], t0
    while t <= t1 + 1e-9:
        rows.append([t, e, n, heading, speed])
        rad = math.radians(heading)
        e, n, t = e + speed * dt * math.sin(rad), n + speed * dt * math.cos(rad), t + dt
    return rows


def manoeuvre(start, heading0, t_turn, new_heading, t_end, speed=V, dt=10.0, t_back=None):
    """Own track: heading0 until t_turn, then new_heading (turning at TURN deg/s), optionally back."""
    rows, (e, n), h, t = [], start, heading0, 0.0
    while t <= t_end + 1e-9:
        rows.append([t, e, n, h, speed])
        want = heading0 if t < t_turn or (t_back is not None and t >= t_back) else new_heading
        d = (want - h + 180) % 360 - 180
        h = (h + max(-TURN * dt, min(TURN * dt, d))) % 360
        rad = math.radians(h)
        e, n, t = e + speed * dt * math.sin(rad), n + speed * dt * math.cos(rad), t + dt
    return rows


def judge(own, other):
    return judge_pair(own, other, "T", safe_distance_m=M, speed_mps=V, turn_rate_deg_s=TURN)


# a ship from starboard on a collision course: she crosses (0, 3000) at t = 600 s, as we would
CROSSER = straight(3000.0, 3000.0, 270.0, V, 0.0, 1500.0)


def test_early_substantial_starboard_alteration_is_compliant():
    (v,) = judge(manoeuvre((0.0, 0.0), 0.0, 200.0, 60.0, 1500.0, t_back=700.0), CROSSER)
    assert v.type == "crossing-give-way"
    assert v.compliant, v.detail


def test_port_turn_in_a_crossing_is_not_compliant():
    (v,) = judge(manoeuvre((0.0, 0.0), 0.0, 200.0, 300.0, 1500.0), CROSSER)
    assert not v.rules["rules 13-15"][0] and "port" in v.detail


def test_late_give_way_is_judged_late():
    # holds on until the range is about a quarter of where the meeting began
    (v,) = judge(manoeuvre((0.0, 0.0), 0.0, 420.0, 90.0, 1500.0), CROSSER)
    assert not v.rules["rule 8/16"][0] and "late" in v.detail


def test_series_of_small_alterations_is_not_readily_apparent():
    (v,) = judge(manoeuvre((0.0, 0.0), 0.0, 200.0, 20.0, 1500.0), CROSSER)
    assert not v.rules["rule 8/16"][0]


def test_stand_on_that_keeps_course_and_speed_is_compliant_and_one_that_turns_early_is_not():
    from_port = straight(-3000.0, 3000.0, 90.0, V, 0.0, 1500.0)
    (kept,) = judge(straight(0.0, 0.0, 0.0, V, 0.0, 1500.0), from_port)
    assert kept.type == "crossing-stand-on"
    assert kept.rules["rule 17"][0] and not kept.rules["safe distance"][0]   # she never gave way
    (early,) = judge(manoeuvre((0.0, 0.0), 0.0, 200.0, 60.0, 1500.0), from_port)
    assert not early.rules["rule 17"][0] and "before Rule 17" in early.detail


def test_head_on_passing_starboard_to_starboard_is_not_compliant():
    reciprocal = straight(0.0, 6000.0, 180.0, V, 0.0, 1500.0)
    (good,) = judge(manoeuvre((0.0, 0.0), 0.0, 200.0, 40.0, 1500.0, t_back=500.0), reciprocal)
    assert good.type == "head-on" and good.compliant, good.detail
    (bad,) = judge(manoeuvre((0.0, 0.0), 0.0, 200.0, 320.0, 1500.0, t_back=500.0), reciprocal)
    assert not bad.compliant and "starboard to starboard" in bad.detail


@pytest.mark.parametrize("offset_m", [0.0, 50.0])
def test_one_meeting_per_pair_however_long(offset_m):
    assert len(judge(straight(0.0, 0.0, 0.0, V, 0.0, 3000.0), straight(offset_m, 6000.0, 180.0, V, 0.0, 3000.0))) == 1


def test_an_overtaking_vessel_may_pass_on_either_side():
    slow_ahead = straight(0.0, 1500.0, 0.0, 0.4 * V, 0.0, 1500.0)
    (v,) = judge(manoeuvre((0.0, 0.0), 0.0, 60.0, 330.0, 1500.0, t_back=600.0), slow_ahead)
    assert v.type == "overtaking" and v.rules["rules 13-15"][0], v.detail


def test_a_stand_on_vessel_giving_way_to_a_third_has_not_broken_rule_17():
    from usv_guidance.eval.judge import _yield_to_give_way

    from_port = straight(-3000.0, 3000.0, 90.0, V, 0.0, 1500.0)
    own = manoeuvre((0.0, 0.0), 0.0, 200.0, 60.0, 1500.0)
    (stand_on,) = judge(own, from_port)
    assert not stand_on.rules["rule 17"][0]
    (give_way,) = judge(own, CROSSER)                 # the crosser from starboard: she must keep clear of it
    assert give_way.type == "crossing-give-way"
    judged = _yield_to_give_way([give_way, stand_on])
    assert all(v.rules.get("rule 17", (True,))[0] for v in judged)
    assert "comes first" in stand_on.rules["rule 17"][1]


def test_rule_17_for_one_stand_on_meeting_licenses_the_action_for_another():
    from usv_guidance.eval.judge import _yield_to_give_way

    from_port = straight(-3000.0, 3000.0, 90.0, V, 0.0, 1500.0)
    own = manoeuvre((0.0, 0.0), 0.0, 200.0, 60.0, 1500.0)
    (early,) = judge(own, from_port)
    assert not early.rules["rule 17"][0]
    licence = type(early)("T9", "overtaken", 0.0, 900.0, 5000.0, t_allowed_s=150.0)
    (judged, _) = _yield_to_give_way([early, licence])
    assert judged.rules["rule 17"][0] and "let her act for T9" in judged.rules["rule 17"][1]
    late = type(early)("T9", "overtaken", 0.0, 900.0, 5000.0, t_allowed_s=400.0)   # not yet allowed at 200 s
    (early2,) = judge(own, from_port)
    assert not _yield_to_give_way([early2, late])[0].rules["rule 17"][0]


def legs(start, plan, t_end, speed=V, dt=10.0):
    """Own track through [(t, heading), ...]: each heading from its time on, turning at TURN."""
    rows, (e, n), h, t = [], start, plan[0][1], 0.0
    while t <= t_end + 1e-9:
        rows.append([t, e, n, h, speed])
        want = [hd for tt, hd in plan if tt <= t][-1]
        d = (want - h + 180) % 360 - 180
        h = (h + max(-TURN * dt, min(TURN * dt, d))) % 360
        rad = math.radians(h)
        e, n, t = e + speed * dt * math.sin(rad), n + speed * dt * math.cos(rad), t + dt
    return rows


def test_an_overtaking_vessel_passing_to_port_alters_apparently():
    """Rule 8 asks for a readily apparent alteration to either side; the side is Rule 13's."""
    slow_ahead = straight(0.0, 1500.0, 0.0, 0.4 * V, 0.0, 1500.0)
    (v,) = judge(legs((0.0, 0.0), [(0.0, 0.0), (60.0, 320.0), (600.0, 0.0)], 1500.0), slow_ahead)
    assert v.rules["rule 8/16"][0] and v.rules["rules 13-15"][0], v.detail


HEAD_ON = straight(0.0, 6000.0, 180.0, V, 0.0, 1500.0)   # meets the own ship at (0, 3000) at 600 s


def test_head_on_turning_back_to_port_once_she_is_abaft_the_beam_is_compliant():
    (v,) = judge(legs((0.0, 0.0), [(0.0, 0.0), (250.0, 60.0), (750.0, 300.0)], 1500.0), HEAD_ON)
    assert v.type == "head-on" and v.compliant, v.detail


def test_head_on_turning_back_to_port_while_she_is_ahead_is_not():
    (v,) = judge(legs((0.0, 0.0), [(0.0, 0.0), (250.0, 60.0), (450.0, 300.0)], 1500.0), HEAD_ON)
    assert v.type == "head-on" and not v.rules["rules 13-15"][0], v.detail


def test_stand_on_acting_when_two_converging_ships_leave_no_joint_escape_has_not_broken_rule_17():
    """Two ships overtaking from both quarters: each alone could still be escaped, together they
    cannot -- Rule 17(b) for the pair licenses the action the single meetings would not."""
    from usv_guidance.eval.judge import Verdict as verdict
    from usv_guidance.eval.judge import _joint_last_moment
    from usv_guidance.kinematics import VesselLimits

    m, v, turn = 3.0, 1.0, 90.0
    t_m = 60.0 / turn + m / v
    own = [[0.0, 0.0, 0.0, 0.0, v], [1.0, 0.0, 1.0, 0.0, v], [2.0, 0.5, 1.87, 30.0, v]]  # acts at 2 s
    p = straight(-4.62, -9.52, 10.7, 1.77, 0.0, 3.0, dt=1.0)    # from the port quarter
    s = straight(6.86, -8.68, 346.1, 1.53, 0.0, 3.0, dt=1.0)    # from the starboard quarter
    early = verdict("P", "overtaken", 0.0, 9.0, 1.0, t_action_s=2.0)
    early.rules["rule 17"] = (False, "acted at 2 s before Rule 17 allowed it")
    other = verdict("S", "overtaken", 0.0, 9.0, 1.0, t_action_s=2.0)
    other.rules["rule 17"] = (False, "acted at 2 s before Rule 17 allowed it")
    judged = _joint_last_moment([early, other], own, {"P": p, "S": s}, m, t_m, VesselLimits(turn, 1.0))
    assert all(x.rules["rule 17"][0] for x in judged), [x.rules for x in judged]
    alone = _joint_last_moment([verdict("P", "overtaken", 0.0, 9.0, 1.0, t_action_s=2.0)], own, {"P": p}, m, t_m,
                               VesselLimits(turn, 1.0))
    assert alone[0].rules == {}          # one meeting: nothing to license jointly


def test_a_port_turn_forced_by_rule_17b_for_a_nearer_ship_breaks_no_later_side_rule():
    from usv_guidance.eval.judge import Verdict, _yield_to_give_way

    def crossing():
        v = Verdict("X", "crossing-give-way", 100.0, 600.0, 900.0, t_action_s=300.0, t_port_s=300.0)
        v.rules["rules 13-15"] = (False, "turned to port")
        return v

    emergency = Verdict("E", "overtaken", 0.0, 400.0, 800.0, t_allowed_s=250.0, t_must_s=250.0)
    (x, _) = _yield_to_give_way([crossing(), emergency])
    assert x.rules["rules 13-15"][0] and "Rule 2(b)" in x.rules["rules 13-15"][1]
    not_yet = Verdict("E", "overtaken", 0.0, 400.0, 800.0, t_allowed_s=250.0, t_must_s=350.0)
    (y, _) = _yield_to_give_way([crossing(), not_yet])
    assert not y.rules["rules 13-15"][0]          # 17(b) came after the port turn: no excuse


def test_a_stand_on_vessel_caught_mid_turn_keeps_the_course_her_turn_ends_on():
    """She was turning back to her course (60 -> 0 deg) when the meeting began at 110 s with
    her bow sweeping through 30 deg: 0 deg is the course she keeps, not 30."""
    own = legs((0.0, 0.0), [(0.0, 60.0), (100.0, 0.0)], 1500.0)
    # a crosser from port, aimed at the own ship's track after the turn; she gives way at 150 s
    t0, e0, n0 = 120.0, own[12][1], own[12][2]
    crosser = legs((e0 - 5.0 * (t0 + 250.0), n0 + 5.0 * 250.0), [(0.0, 90.0), (150.0, 180.0)], 1500.0)
    (v,) = judge(own, crosser)
    assert v.type == "crossing-stand-on" and v.t_start_s == 110.0
    assert v.rules["rule 17"][0], v.detail


@pytest.mark.parametrize("t_turn_s, excused", [(130.0, True), (150.0, True), (90.0, False)])
def test_a_stand_on_vessel_giving_way_so_early_that_the_third_meeting_never_began_has_not_broken_rule_17(
        t_turn_s, excused):
    """Stand-on to a crosser from port, she turns 60 deg to starboard for a crosser from
    starboard (both on collision courses) before the judge's meeting with that one begins (at
    229 s, when it comes within Eq. (14)'s reach) -- and because she turned, it never does. Within
    one manoeuvre time (120 s) of that start she was giving way, early; 139 s before it she was
    not yet bound to, and has left her stand-on course for nothing."""
    from usv_guidance.eval.judge import _giving_way_early, _yield_to_give_way

    from_port = straight(-2400.0, 2400.0, 90.0, V, 0.0, 1500.0)
    from_starboard = straight(3300.0, 3300.0, 270.0, V, 0.0, 1500.0)   # meets her at (0, 3300) at 660 s
    own = manoeuvre((0.0, 0.0), 0.0, t_turn_s, 60.0, 1500.0)
    assert judge_pair(own, from_starboard, "S", safe_distance_m=M, speed_mps=V, turn_rate_deg_s=TURN) == []
    (stand_on,) = judge(own, from_port)
    assert not stand_on.rules["rule 17"][0]
    (judged,) = _giving_way_early(_yield_to_give_way([stand_on]), own, {"S": from_starboard, "T": from_port}, M, V, TURN)
    assert judged.rules["rule 17"][0] is excused, judged.rules
    if excused:
        assert "keep out of the way of S (crossing-give-way" in judged.rules["rule 17"][1]
    # a crosser from starboard that would pass clear ahead is no duty, however near
    clear = straight(3300.0, 4500.0, 270.0, V, 0.0, 1500.0)
    (alone,) = _giving_way_early([judge(own, from_port)[0]], own, {"S": clear, "T": from_port}, M, V, TURN)
    assert not alone.rules["rule 17"][0]


def test_a_side_the_other_vessel_forced_by_turning_to_port_is_not_hers():
    """Head-on, she alters to starboard; the other turns 60 deg to port (breaking Rule 14) and they
    pass starboard to starboard: her side is kept. Crossing, she gives way to starboard; the
    stand-on crosser turns 40 deg to port (Rule 17(c)) and she ends ahead of the new bow. Her
    own port turn is judged as before, whatever the other did."""
    reciprocal_to_port = manoeuvre((0.0, 6000.0), 180.0, 250.0, 120.0, 1500.0)
    own = manoeuvre((0.0, 0.0), 0.0, 200.0, 40.0, 1500.0, t_back=500.0)
    (v,) = judge(own, reciprocal_to_port)
    assert v.type == "head-on" and v.compliant, v.detail
    assert "starboard to starboard after she turned to port" in v.detail
    (port,) = judge(manoeuvre((0.0, 0.0), 0.0, 200.0, 320.0, 1500.0, t_back=500.0), reciprocal_to_port)
    assert not port.rules["rules 13-15"][0] and "turned to port" in port.rules["rules 13-15"][1]
    crosser_to_port = manoeuvre((3000.0, 3000.0), 270.0, 250.0, 230.0, 1500.0)
    (x,) = judge(manoeuvre((0.0, 0.0), 0.0, 200.0, 60.0, 1500.0, t_back=700.0), crosser_to_port)
    assert x.type == "crossing-give-way" and x.compliant, x.detail
    assert "ahead of her bow after she turned to port" in x.detail
    # the same passing with the other holding on is hers
    (bad,) = judge(manoeuvre((0.0, 0.0), 0.0, 200.0, 320.0, 1500.0, t_back=500.0), straight(0.0, 6000.0, 180.0, V, 0.0, 1500.0))
    assert "passed starboard to starboard" in bad.detail and not bad.compliant


@pytest.mark.parametrize("new_heading, apparent", [(60.0, True), (90.0, True), (20.0, False)])
def test_an_alteration_that_opened_the_range_at_once_is_measured_whole(new_heading, apparent):
    """Overtaking a ship 600 m ahead making 4.5 m/s, she turns at once: past 26 deg the range
    opens, so the closest approach comes 8 s into the turn, at 24 deg. A 60 deg alteration made
    so early is readily apparent all the same; 20 deg is not, however early."""
    other = straight(0.0, 600.0, 0.0, 4.5, 0.0, 900.0, dt=1.0)
    (v,) = judge(manoeuvre((0.0, 0.0), 0.0, 0.0, new_heading, 900.0, dt=1.0, t_back=400.0), other)
    assert v.type == "overtaking" and (v.t_cpa_s < 15.0 or not apparent)
    assert v.rules["rule 8/16"][0] is apparent, v.detail
