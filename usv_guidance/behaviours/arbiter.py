"""The helm: one decision against all targets, from the behaviours' objective functions.

Every behaviour scores every candidate manoeuvre (a course and a speed, ``prediction``);
the arbiter adds the scores and takes the cheapest candidate -- the least-bad lawful
manoeuvre when the rules pull different ways. The terms, each documented in its module:

=====================  =========================================================
``collision risk``     ``safety``: the closest approach to every nearby target >= m
``grounding``          ``safety``: the path stays off the rocks and on the chart
``rule 13/14/15/17``   ``overtaking``, ``head_on``, ``give_way``, ``stand_on``: one
                       per open encounter whose closest approach is still ahead
``rule 8``             ``steadiness``: hold a decision, no series of small changes
``waypoint``           ``waypoint``: stay near what the global mode would steer
``way back``           ``way_back``: after the horizon, the way to the waypoint opens soon
=====================  =========================================================

Once the closest approach of a head-on or crossing give-way meeting has passed (latched:
it does not return when a turn brings the range down again), Rules 14/15 still score the
candidates that would close the range again, until the meeting ends -- she does not come
back to port across the passing. The same holds for a stand-on vessel acting for a vessel
on her port side (Rule 17(c)). Other meetings' rule terms end at the closest approach.

Rule terms are not applied to a vessel lying stopped (``situation.NOT_UNDER_WAY_FRACTION``):
she is kept clear of like a rock, and passed on whichever side is best.

While Rule 17(b) holds for one vessel (the own ship alone must avoid her, now), the side
rules of meetings whose closest approach comes later are suspended: the own ship takes
"such action as will best aid to avoid collision" with the vessel at hand, and the
immediate danger comes first (Rule 2(b)). Those later vessels are still kept clear of by
the safety behaviour, and their rules return once the danger has passed.

The decision carries why: the term that most separates it from simply following the
waypoint, the encounter it serves, and the predicted closest approach.

The behaviour modules are the definition of every term. With the compiled kernels (the
default) the arithmetic of all of them -- the terms, their sum, the way back for the
candidates that can still win, and the picks -- is one pass of ``kernels.arbiter_terms``;
which rule applies to each meeting and which of its branches (``ruled``, ``_rule_form``),
and which meetings the way back must wait for, are still chosen here, in Python, as the
modules choose them. The two give the same terms to the bit, and so the same decision
(``tests/test_arbiter_compiled.py``); a change to a behaviour's formula is a change to the
kernel too, and that test fails until both agree.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from usv_guidance import kernels
from usv_guidance.behaviours import give_way, head_on, overtaking, safety, stand_on, steadiness, way_back, waypoint
from usv_guidance.behaviours.situation import KEEP_COURSE_DEG, MARGIN, PORT_TOLERANCE_DEG, Situation
from usv_guidance.colregs import Action, EncounterType
from usv_guidance.encounters import CLEAR_CPA_FACTOR, CLEAR_RANGE_FACTOR, RESUME_SAMPLES
from usv_guidance.traffic import Traffic

RUNNERS_UP = 6                  # candidates offered to the helm when the chosen one cannot be flown
WAY_BACK_FIRST = 6              # candidates whose way back is worked out before the rest are bounded

RULES: dict[EncounterType, tuple[str, Callable]] = {
    EncounterType.HEAD_ON: ("rule 14", head_on.cost),
    EncounterType.OVERTAKING: ("rule 13", overtaking.cost),
    EncounterType.CROSSING_GIVE_WAY: ("rule 15", give_way.cost),
    EncounterType.CROSSING_STAND_ON: ("rule 17", stand_on.cost),
    EncounterType.OVERTAKEN: ("rule 17", stand_on.cost),
}


@dataclass(frozen=True)
class Decision:
    heading_deg: float
    speed_mps: float
    speed_factor: float
    rule: str                # the term that made the difference ("waypoint" when none did)
    target_id: str           # the vessel it is about ("" when none)
    cpa_m: float             # predicted closest approach to the nearest target, with this decision
    cpa_target_id: str
    terms: dict              # name -> cost of the chosen candidate
    runners_up: tuple = ()   # (heading_deg, speed_mps, speed_factor, cpa_m) of the next cheapest candidates


def keeps_side_past_cpa(enc) -> bool:
    """A meeting whose closest approach has passed keeps its side rule on the candidates that
    would close the range again: head-on and crossing give-way (Rules 14/15), and a stand-on
    vessel acting for a vessel on her port side (Rule 17(c)). Without the latch for the
    stand-on vessel, a turn back to port for her waypoint brought the other closing again
    half-way through it, the rule returned and turned her away, the range opened, and she
    alternated step by step, running ahead of the other (usv random-1-0743)."""
    if not enc.past_cpa:
        return False
    if enc.type in (EncounterType.HEAD_ON, EncounterType.CROSSING_GIVE_WAY):
        return True
    return (enc.stand_on and enc.action in (Action.RULE17_MAY, Action.RULE17_MUST)
            and Situation.on_port_side_at_start(enc))


def ruled(s: Situation):
    """The open encounters whose COLREGS rule scores the candidates now, in order, each as
    (encounter, target index, latched): latched past the closest approach, the rule counts only
    on the candidates that would close the range again (``keeps_side_past_cpa``)."""
    emergency = min((geo.tcpa_s for enc, geo, _ in s.encounters
                     if enc.action is Action.RULE17_MUST and geo.tcpa_s > 0), default=math.inf)
    stopped = s.lies_stopped()
    for enc, geo, i in s.encounters:
        latched = keeps_side_past_cpa(enc)
        # Rules 14/15 past the closest approach: only on the candidates that would close
        # the range again (Rule 8(d): "until the other vessel is finally past and clear").
        # Without this the side rules lapse at the closest approach, a course to port
        # re-closes the range, and they return: a zigzag to port across the passing.
        if not latched and geo.tcpa_s <= 0:   # the closest approach has passed: safety alone keeps her clear
            continue
        if geo.tcpa_s > emergency:   # Rule 2(b): the vessel that must be avoided now comes first
            continue
        if stopped[i]:
            continue          # she lies stopped: an obstacle to keep clear of, no side to keep
        yield enc, i, latched


def behaviour_terms(s: Situation) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Every behaviour's objective over the candidates but the way back, by name (rules per
    encounter), and their sum in the dict's order: the modules' own arithmetic."""
    terms = {
        "collision risk": safety.collision_risk(s),
        "grounding": safety.grounding(s),
        "rule 8": steadiness.change_of_decision(s),
        "waypoint": waypoint.deviation(s),
    }
    for enc, i, latched in ruled(s):
        ahead = None
        if latched:
            ahead = s.pred.tcpa_s[:, i] > 0
            if not ahead.any():
                continue
        name, rule = RULES[enc.type]
        key = f"{name}:{enc.other}"
        c = rule(s, enc, i)
        terms[key] = terms.get(key, 0.0) + (c if ahead is None else c * ahead)
    return terms, sum(terms.values())


def terms_of(s: Situation) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Every behaviour's objective over the candidates, by name (rules per encounter), and their
    sum: ``sum(terms.values())`` in the dict's order (the way back, added last, onto the sum of
    the others, which bounded it). The modules' own arithmetic, or with the compiled kernels
    one pass of all of it (``_compiled_terms_of``): the same values, exactly."""
    if kernels.compiled():
        return _compiled_terms_of(s)[:2]
    terms, so_far = behaviour_terms(s)
    # the way back is the dearest term to work out, and it only adds: work it out for the
    # few cheapest candidates first, then for those still cheaper than the best of them
    # (the others cannot win; they are left at 0)
    order = so_far.argsort(kind="stable")
    first = order[:WAY_BACK_FIRST]
    back = way_back.waiting(s, first)
    bound = float((so_far + back)[first].min())
    rest = order[WAY_BACK_FIRST:]
    rest = rest[so_far[rest] <= bound]
    if len(rest):
        back = back + way_back.waiting(s, rest)
    terms["way back"] = back
    return terms, so_far + back


# The compiled pass (``kernels.arbiter_terms``) does the modules' arithmetic in their order; the
# choices that depend on a whole meeting (which rule, which of its branches) are made here, in
# Python, as the modules make them. A change to a behaviour's formula must be made in the kernel
# too: tests/test_arbiter_compiled.py compares every term, bit for bit, on recorded decisions.
_WEIGHTS = np.array([
    MARGIN, CLEAR_CPA_FACTOR, safety.W_RISK, safety.W_NEAR, safety.W_UNDER, safety.W_COLLISION, safety.W_DEPTH,
    safety.W_INTRUSION, safety.W_GROUND, steadiness.W_CHANGE, steadiness.W_SMALL, steadiness.APPARENT_DEG,
    waypoint.W_COURSE, waypoint.W_SPEED, PORT_TOLERANCE_DEG, KEEP_COURSE_DEG, give_way.W_SMALL,
    give_way.MIN_ALTERATION_DEG, give_way.W_AHEAD, head_on.W_STARBOARD_PASS, stand_on.W_KEEP], dtype=float)
_SIDE = {   # the rules whose form is fixed by the meeting's type: (form, weight of a port turn)
    EncounterType.CROSSING_GIVE_WAY: (1, give_way.W_PORT),
    EncounterType.HEAD_ON: (2, give_way.W_PORT),
}


def _rule_form(s: Situation, enc, i: int) -> tuple[int, float]:
    """Which of the kernel's forms ``RULES[enc.type]`` computes for this meeting, and its weight."""
    side = _SIDE.get(enc.type)
    if side is not None:
        return side
    if enc.type is EncounterType.OVERTAKING:
        return (4 if s.forward_of_target_beam(i) else 3), overtaking.W_PORT
    # stand_on.cost: Rule 17 for a crossing stand-on vessel and for one being overtaken
    if s.bound_to_keep(enc):
        return 5, 0.0
    if (enc.action is Action.KEEP and s.past_goal(enc.ref_heading_deg)) or not s.on_port_side_at_start(enc):
        return 6, 0.0
    return 7, (stand_on.W_PORT if enc.action is Action.RULE17_MAY else stand_on.W_PORT_MUST)


def _compiled_terms_of(s: Situation) -> tuple[dict[str, np.ndarray], np.ndarray, list | None]:
    """``terms_of`` in one compiled pass, and ``_picks``'s indices from the same pass (None when
    the reference had to do it)."""
    encounters = s.encounters
    row = {}
    enc_i, enc_f = [[], []], [[], []]
    for k, (enc, _, i) in enumerate(encounters):
        row[id(enc)] = k
        enc_i[0].append(i)
        enc_i[1].append(1 if s.bound_to_keep(enc) else 2 if enc.action is Action.RULE17_MUST else 0)
        enc_f[0].append(enc.ref_heading_deg)
        enc_f[1].append(enc.ref_speed_mps)
    keys, rule_i, rule_w = [], [[], [], []], []
    for enc, i, latched in ruled(s):
        keys.append(f"{RULES[enc.type][0]}:{enc.other}")
        form, weight = _rule_form(s, enc, i)
        rule_i[0].append(row[id(enc)])
        rule_i[1].append(form)
        rule_i[2].append(latched)
        rule_w.append(weight)
    if len(set(keys)) < len(keys):   # two meetings with one vessel: the reference adds them up
        with kernels.use_reference():
            return (*terms_of(s), None)
    p, cand, limits = s.pred, s.cand, s.limits
    d_left = waypoint.distance_left_from_m(s)
    gx, gy = (float(s.goal_m[0]), float(s.goal_m[1])) if s.goal_m is not None else (0.0, 0.0)
    meet_i = [[], [], []]
    for enc, _ in way_back.meetings(s):
        beam, no_port = way_back.meeting_flags(enc)
        meet_i[0].append(row[id(enc)])
        meet_i[1].append(beam)
        meet_i[2].append(no_port)
    last = s.previous or (0.0, 0.0)
    m = s.safe_distance_m
    turn_rate, accel = (limits.max_turn_rate_deg_s, limits.max_accel_mps2) if limits is not None else (1.0, 1.0)
    scalars = np.array([p.horizon_s, m, s.nominal_heading_deg, s.previous is not None, last[0], last[1],
                        d_left is not None, gx, gy, d_left or 1.0, s.cruise_mps, turn_rate, accel, RESUME_SAMPLES,
                        CLEAR_RANGE_FACTOR * m, CLEAR_CPA_FACTOR * m, WAY_BACK_FIRST, RUNNERS_UP,
                        p.intrusion is None], dtype=float)
    traffic = Traffic.of(s.targets)
    terms, present, total, picks = kernels.arbiter_terms(
        cand.headings_deg, cand.speed_factors, cand.speeds_mps, p.cpa_m, p.tcpa_s,
        p.range_m if p.range_m is not None else np.zeros(p.cpa_m.shape[1]), p.intrusion, p.t_ground_s, p.east_m, p.north_m,
        p.rel_east_at_cpa_m, p.rel_north_at_cpa_m, traffic.cog_deg, traffic.east_m, traffic.north_m, traffic.sog_mps,
        traffic.radius_m, s.lies_stopped(),
        np.array(enc_i, dtype=np.int64).reshape(2, -1), np.array(enc_f, dtype=float).reshape(2, -1),
        np.array(rule_i, dtype=np.int64).reshape(3, -1), np.array(rule_w, dtype=float),
        np.array(meet_i, dtype=np.int64).reshape(3, -1), way_back.WAITS_ARRAY, scalars, _WEIGHTS)
    out = {"collision risk": terms[0], "grounding": terms[1], "rule 8": terms[2], "waypoint": terms[3]}
    for r, key in enumerate(keys):
        if present[r]:
            out[key] = terms[4 + r]
    out["way back"] = terms[4 + len(keys)]
    return out, total, picks.tolist()


def _picks(s: Situation, total: np.ndarray) -> list:
    """The cheapest candidate, the reference (the waypoint's course at cruise speed), the target
    nearest to the cheapest (-1: none), how many runners-up, then the runners-up (the next
    cheapest, in order)."""
    best = int(total.argmin())
    nominal = s.off_nominal_deg + 1000.0 * (1.0 - s.cand.speed_factors)
    j = int(np.argmin(s.pred.cpa_m[best])) if s.targets else -1
    order = total.argsort(kind="stable")
    next_ = order[1:1 + RUNNERS_UP]
    next_ = next_[next_ != best]
    return [best, int(nominal.argmin()), j, len(next_), *next_.tolist()]


def decide(s: Situation) -> Decision:
    if kernels.compiled():
        terms, total, picks = _compiled_terms_of(s)
    else:
        (terms, total), picks = terms_of(s), None
    best, ref, j, n_next, *next_ = picks or _picks(s, total)
    next_ = next_[:n_next]
    rule, target = "waypoint", ""
    if best != ref:   # the reference: follow the waypoint at cruise speed
        gains = {k: float(v[ref] - v[best]) for k, v in terms.items() if k != "waypoint"}
        key = max(gains, key=gains.get)
        if gains[key] > 0:
            rule, _, target = key.partition(":")
    cpa, cpa_target = math.inf, ""
    if s.targets:
        cpa, cpa_target = float(s.pred.cpa_m[best, j]), s.targets[j].target_id
        if not target and rule == "collision risk":
            target = cpa_target
    # each runner-up's nearest approach by NumPy's own min (which of -0.0 and 0.0 it keeps is its own)
    nearest = s.pred.cpa_m[next_].min(axis=1).tolist() if s.targets else [math.inf] * len(next_)
    runners_up = tuple(zip(s.cand.headings_deg[next_].tolist(), s.cand.speeds_mps[next_].tolist(),
                           s.cand.speed_factors[next_].tolist(), nearest))
    return Decision(float(s.cand.headings_deg[best]), float(s.cand.speeds_mps[best]),
                    float(s.cand.speed_factors[best]), rule, target, cpa, cpa_target,
                    {k: float(v[best]) for k, v in terms.items()}, runners_up)
