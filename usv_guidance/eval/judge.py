"""An independent COLREGS judge: meetings found and scored from the true tracks alone.

It never reads the planner's labels. It follows the protocol-based idea of Woerner (MIT,
2016-2019: each rule is a protocol with measurable conditions, scored per encounter),
simplified to one pass/fail per rule and a meeting compliant when every rule that applies
passes:

* **Meeting.** From the tracks of two vessels ([t, east, north, heading, speed] rows), at
  each sample the judge computes range, closest approach and its time, both holding course
  and speed. A meeting begins at the first sample with a risk of collision inside the
  judge's horizon: closest approach under m, still ahead, and range under
  ``m + max(v, v_close) * T`` with ``T`` three manoeuvre times of the judged vessel
  (``timing.manoeuvre_time_s``). It ends when the range has opened past the same distance
  after the closest approach. Its class is the COLREGS geometry at the start
  (``colregs.classify``, the sector definitions of Rules 13-15).
* **Safe distance**: the smallest range in the meeting is at least m.
* **Rule 8 and 16** (give-way, head-on, overtaking): an action -- a course change of 5 deg or
  a speed change of a tenth -- starts while the range is still at least ``EARLY_FRACTION``
  (0.5) of ``m + v_close * T``, the range at which the closest approach is one horizon
  away at the closing speed of the start ("early"); before the closest approach (or within one
  manoeuvre time of the action's start, when that ends later: an alteration that opened the
  range at once put the closest approach in its first seconds) the
  course alters by at least ``APPARENT_DEG`` (30, to either side: the side is judged under
  Rules 13-15) or the speed falls to half ("readily
  apparent"), and it gets there within one manoeuvre time of its start ("not a succession
  of small alterations").
* **Rules 13-15** (correct side): in a crossing or head-on meeting, before the closest
  approach -- or before the other vessel is abaft the beam with the range opening, when
  that comes first: the passing has happened -- no course more than
  ``PORT_TOLERANCE_DEG`` (5) to port of the course at the start
  (Rule 13 lets an overtaking vessel pass on either side); a crossing give-way vessel
  does not pass ahead of the other's bow within 2 m; in a head-on meeting the other vessel
  passes on the own port side. Those two are the other vessel's doing, not hers, once the other
  has turned more than ``PORT_TOLERANCE_DEG`` to port before the closest approach (a head-on
  vessel breaking Rule 14, a stand-on vessel Rule 17(c): the late turn the wrong way of the
  imperfect world); her own port turn is still judged.
* **Rule 17** (stand-on, overtaken): course within 5 deg and speed within a tenth of the
  start until Rule 17 allows an action -- the other vessel has held her course and speed and
  the closest approach is within two manoeuvre times (a)(ii), or within 1.25 (b), in time
  or in range at the closing speed, or (b) once the best full alteration at the judged
  vessel's turn rate, which had opened it to m, could no longer open the closest approach to 1.25 m
  (``kinematics.escape_cpa_m``, from her true state) -- and no turn to port for a vessel on the own port side
  before (b). With several vessels about, a stand-on vessel that alters while she is keeping
  out of the way of a third vessel (that meeting begun, its closest approach ahead), or
  while Rule 17 already lets her act for a third vessel, has not broken Rule 17: one course
  cannot be kept for one ship and changed for another -- nor when she gave way to the third
  so early that its meeting never began (``_giving_way_early``). Nor has one that acted when her
  best full alteration could no longer clear all the vessels of the open meetings together.
  A port turn made while Rule 17(b) held for a vessel met sooner breaks no side rule of a
  meeting whose closest approach comes later (Rule 2(b): the immediate danger first).
  A stand-on vessel caught by the start of a meeting in the middle of a turn (she was
  resuming her course, say) keeps the course that turn ends on: she cannot be bound to a
  heading she was only sweeping through. (A give-way vessel's turn under way at the start
  is her action, early.)

A meeting that opens with the closest approach already within one manoeuvre time (a ship
that appeared at close quarters) is judged on the safe distance alone: no rule of conduct
can be met in time. Such meetings are counted as ``close_quarters``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from usv_guidance.colregs import EncounterType, classify, cpa_tcpa, relative_bearing_deg
from usv_guidance.encounters import trigger_range_m
from usv_guidance.geometry import velocity_en, wrap_deg_180
from usv_guidance.kinematics import KinematicState, VesselLimits, escape_cpa_m, joint_escape_m
from usv_guidance.margins import MARGINS
from usv_guidance.timing import HORIZON_MANOEUVRES, RULE17_MAY_MANOEUVRES, RULE17_MUST_MANOEUVRES, manoeuvre_time_s

EARLY_FRACTION = 0.5
APPARENT_DEG = 30.0
PORT_TOLERANCE_DEG = 5.0
ACTION_DEG = 5.0
ACTION_SPEED_FRACTION = 0.1
SETTLED_DEG = 0.5          # a heading changing less than this between samples is steady
RULES = ("safe distance", "rule 8/16", "rules 13-15", "rule 17")


@dataclass
class Verdict:
    other: str
    type: str
    t_start_s: float
    t_cpa_s: float
    min_range_m: float
    rules: dict = field(default_factory=dict)    # rule -> (passed, detail)
    close_quarters: bool = False
    t_action_s: float | None = None              # when the judged vessel first altered course or speed
    t_allowed_s: float | None = None             # stand-on: when Rule 17 first let her act
    t_must_s: float | None = None                # stand-on: when Rule 17(b) began to hold
    t_port_s: float | None = None                # crossing or head-on: when she first turned to port

    @property
    def compliant(self) -> bool:
        return all(ok for ok, _ in self.rules.values())

    @property
    def detail(self) -> str:
        bad = [f"{k}: {d}" for k, (ok, d) in self.rules.items() if not ok]
        return "; ".join(bad) if bad else "; ".join(d for _, d in self.rules.values() if d)

    def to_dict(self) -> dict:
        return {"t_s": self.t_start_s, "other": self.other, "type": self.type, "compliant": self.compliant,
                "detail": self.detail, "min_range_m": round(self.min_range_m, 3), "t_cpa_s": self.t_cpa_s,
                "close_quarters": self.close_quarters,
                "rules": {k: bool(ok) for k, (ok, _) in self.rules.items()}}


def _resample(track: list, times: np.ndarray) -> np.ndarray:
    """Rows at ``times``: the track's own sample, or its last one (a vessel that has stopped)."""
    arr = np.asarray(track, dtype=float)
    idx = np.clip(np.searchsorted(arr[:, 0], times + 1e-9) - 1, 0, len(arr) - 1)
    out = arr[idx].copy()
    ended = times > arr[-1, 0] + 1e-9
    out[ended, 4] = 0.0
    return out


def judge_pair(own_track: list, other_track: list, other: str, *, safe_distance_m: float, speed_mps: float,
               turn_rate_deg_s: float, accel_mps2: float = 1.0) -> list[Verdict]:
    """Every meeting of the own vessel with one other vessel, judged."""
    m = safe_distance_m
    t_m = manoeuvre_time_s(m, speed_mps, turn_rate_deg_s)
    horizon = HORIZON_MANOEUVRES * t_m
    times = np.asarray([r[0] for r in own_track], dtype=float)
    a, b = _resample(own_track, times), _resample(other_track, times)
    ah, bh = np.radians(a[:, 3]), np.radians(b[:, 3])
    ave, avn = a[:, 4] * np.sin(ah), a[:, 4] * np.cos(ah)
    bve, bvn = b[:, 4] * np.sin(bh), b[:, 4] * np.cos(bh)
    rx, ry = b[:, 1] - a[:, 1], b[:, 2] - a[:, 2]
    vx, vy = bve - ave, bvn - avn
    rng = np.hypot(rx, ry)
    cpa, tcpa = cpa_tcpa(rx, ry, vx, vy)
    cpa, tcpa = np.atleast_1d(cpa), np.atleast_1d(tcpa)
    closing = np.where(rng > 0, -(rx * vx + ry * vy) / np.where(rng > 0, rng, 1.0), 0.0)
    reach = trigger_range_m(m, a[:, 4], closing, horizon)
    risk = (cpa < m) & (tcpa > 0) & (rng < reach)
    limits = VesselLimits(turn_rate_deg_s, accel_mps2)
    verdicts = []
    k = 0
    n = len(times)
    while k < n:
        if not risk[k]:
            k += 1
            continue
        start = k
        reach0 = reach[start]
        # the meeting lasts until the range opens past the horizon distance after the closest approach
        j = start + int(np.argmin(rng[start:]))
        end = j
        while end < n - 1 and not (rng[end] > reach0 and end > j):
            end += 1
        early_range = m + max(closing[start], 0.0) * horizon   # where the closest approach is one horizon away
        verdicts.append(_score(a, b, times, (start, j, end), (rng, tcpa, closing), early_range, other, m, t_m, limits))
        k = end + 1
    return verdicts


def _score(a, b, times, span, geometry, early_range, other, m, t_m, limits) -> Verdict:
    """One meeting's verdict: the own track ``a`` and the other's ``b`` at ``times``, the meeting's
    ``span`` (start, closest approach, end: sample indices) and ``geometry`` (range, tcpa,
    closing speed at every sample)."""
    start, j, end = span
    rng, tcpa, closing = geometry
    kind = classify(a[start, 1], a[start, 2], a[start, 3], a[start, 4], b[start, 1], b[start, 2], b[start, 3], b[start, 4])
    v = Verdict(other, str(kind), float(times[start]), float(times[j]), float(rng[start:end + 1].min()))
    v.rules["safe distance"] = (v.min_range_m >= m, f"closest {v.min_range_m:.1f} m (safe {m:.1f} m)")
    if tcpa[start] <= t_m:
        v.close_quarters = True
        return v
    stand_on = kind in (EncounterType.CROSSING_STAND_ON, EncounterType.OVERTAKEN)
    ref = start
    if stand_on:   # a turn already under way when the meeting began is her course: let it finish
        while ref < j and start > 0 and abs(wrap_deg_180(a[ref, 3] - a[ref - 1, 3])) >= SETTLED_DEG:
            ref += 1
    h0, s0 = a[ref, 3], a[ref, 4]
    seg = slice(start, j + 1)
    turn = wrap_deg_180(a[seg, 3] - h0)
    speed = a[seg, 4]
    acted = (np.abs(turn) >= ACTION_DEG) | (np.abs(speed - s0) >= ACTION_SPEED_FRACTION * max(s0, 1e-6))
    acted[:ref - start] = False
    first = int(np.argmax(acted)) if acted.any() else None
    v.t_action_s = None if first is None else float(times[start + first])
    if stand_on:
        # Rule 17: when may she act? the other has held course and speed, and the CPA is near
        bk0, bs0 = b[start, 3], b[start, 4]
        other_held = np.cumprod((np.abs(wrap_deg_180(b[seg, 3] - bk0)) < ACTION_DEG)
                                & (np.abs(b[seg, 4] - bs0) <= ACTION_SPEED_FRACTION * max(bs0, 0.1))).astype(bool)
        def within(n_manoeuvres: float) -> np.ndarray:  # in time, or in range at the closing speed
            t = n_manoeuvres * t_m
            return (tcpa[seg] <= t) | (rng[seg] <= trigger_range_m(m, 0.0, closing[seg], t))

        must = within(RULE17_MUST_MANOEUVRES) | _last_moment(a[seg], b[seg], m, t_m, limits)
        may = (other_held & within(RULE17_MAY_MANOEUVRES)) | must
        t_may = int(np.argmax(may)) if may.any() else len(turn)
        v.t_allowed_s = float(times[start + t_may]) if may.any() else None
        t_must = int(np.argmax(must)) if must.any() else len(turn)
        v.t_must_s = float(times[start + t_must]) if must.any() else None
        kept = first is None or first >= t_may
        detail = "kept course and speed" if first is None else (
            f"acted at {times[start + first]:.0f} s" + ("" if kept else " before Rule 17 allowed it"))
        port_side = relative_bearing_deg(a[start, 1], a[start, 2], h0, b[start, 1], b[start, 2]) > 180.0
        port_turn = port_side and bool((turn[max(t_may, ref - start):t_must] < -PORT_TOLERANCE_DEG).any())
        if port_turn:
            detail += "; turned to port for a vessel on the port side"
        v.rules["rule 17"] = (kept and not port_turn, detail)
        return v
    # give-way, head-on, overtaking
    # Rule 8 asks for an apparent alteration to either side; the side is Rules 13-15's business.
    # It is measured to the closest approach, or to one manoeuvre time after it began when that
    # is later: an alteration begun so early that it opens the range at once puts the closest
    # approach in its first seconds, and is no smaller for that
    size, made = np.abs(turn), speed
    span8 = times[seg]
    if first is not None:
        last = min(int(np.searchsorted(times, times[start + first] + t_m + 1e-9)) - 1, end)
        if last > j:
            size, made = np.abs(wrap_deg_180(a[start:last + 1, 3] - h0)), a[start:last + 1, 4]
            span8 = times[start:last + 1]
    apparent = bool((size >= APPARENT_DEG).any() or (made <= 0.5 * s0).any())
    early = first is not None and rng[start + first] >= min(EARLY_FRACTION * early_range, rng[start])
    single = False
    if first is not None:
        window = (span8 - times[start + first]) <= t_m
        single = bool(((size >= APPARENT_DEG) & window).any() or ((made <= 0.5 * s0) & window).any())
    if first is None:
        d8 = "did not act"
    else:
        d8 = (f"acted at range {rng[start + first]:.0f} m ({'early' if early else 'late'}), "
              f"altered {size.max():.0f} deg" + ("" if single or not apparent else " in small steps"))
    v.rules["rule 8/16"] = (apparent and early and single, d8)
    # Rule 13 lets an overtaking vessel pass on either side; Rules 14 and 15 do not, until the
    # other vessel is past: the closest approach, or earlier once she is abaft the own beam with
    # the range opening (the passing has happened; Rule 8(d)'s "past and clear")
    rel = np.asarray(relative_bearing_deg(a[seg, 1], a[seg, 2], a[seg, 3], b[seg, 1], b[seg, 2]))
    past = (rel > 90.0) & (rel < 270.0) & (closing[seg] < 0) & (rng[seg] > m)
    side_end = int(np.argmax(past)) if past.any() else len(turn)
    to_port = turn[:side_end] < -PORT_TOLERANCE_DEG
    port = kind is not EncounterType.OVERTAKING and bool(to_port.any())
    if port:
        v.t_port_s = float(times[start + int(np.argmax(to_port))])
    side_ok, d13 = not port, "turned to port" if port else (
        "passed on either side (Rule 13)" if kind is EncounterType.OVERTAKING else "kept to starboard")
    rel_e, rel_n = a[j, 1] - b[j, 1], a[j, 2] - b[j, 2]
    # the other vessel's own port turn before the closest approach broke her rule (Rule 14 head-on;
    # Rule 17(c) as the stand-on vessel of a crossing): the side they then passed on is hers
    other_port = bool((wrap_deg_180(b[seg, 3] - b[start, 3]) < -PORT_TOLERANCE_DEG).any())
    if kind is EncounterType.CROSSING_GIVE_WAY:
        brad = math.radians(b[j, 3])
        ahead = rel_e * math.sin(brad) + rel_n * math.cos(brad) > 0 and rng[j] < 2 * m
        if ahead and other_port:
            d13 += "; crossed ahead of her bow after she turned to port"
        elif ahead:
            side_ok, d13 = False, d13 + "; crossed ahead of her bow"
    if kind is EncounterType.HEAD_ON:
        port_pass = relative_bearing_deg(a[j, 1], a[j, 2], a[j, 3], b[j, 1], b[j, 2]) > 180.0
        if not port_pass and other_port:
            d13 += "; passed starboard to starboard after she turned to port"
        elif not port_pass:
            side_ok, d13 = False, d13 + "; passed starboard to starboard"
    v.rules["rules 13-15"] = (side_ok, d13)
    return v


def _last_moment(a: np.ndarray, b: np.ndarray, m: float, t_m: float, limits: VesselLimits) -> np.ndarray:
    """Per sample: the best full alteration from the judged vessel's true state no longer opens
    the closest approach to ``SafetyMargins.last_moment`` x m within three manoeuvre times."""
    out = np.zeros(len(a), dtype=bool)
    could = False   # her own action has opened m at some sample: only then is there a last moment
    for k in range(len(a)):
        state = KinematicState(a[k, 1], a[k, 2], a[k, 3], a[k, 4])
        best = escape_cpa_m(state, limits, b[k, 1], b[k, 2], b[k, 3], b[k, 4], HORIZON_MANOEUVRES * t_m)[0]
        could = could or best >= m
        if could and best < MARGINS.last_moment * m:
            out[k:] = True
            break
    return out


def judge_run(result_json: dict, scenario) -> dict[str, list[Verdict]]:
    """Meetings of every guided vessel of a ``SimResult.to_json()`` with every other vessel."""
    specs = {s.name: s for s in scenario.vessels}
    tracks = {v["name"]: v["track"] for v in result_json["vessels"]}
    out: dict[str, list[Verdict]] = {}
    for v in result_json["vessels"]:
        if v["guidance"] == "straight":
            continue
        spec = specs[v["name"]]
        verdicts = []
        for name, track in tracks.items():
            if name != v["name"]:
                verdicts += judge_pair(v["track"], track, name, safe_distance_m=scenario.safe_distance_m,
                                       speed_mps=spec.speed_mps, turn_rate_deg_s=spec.max_turn_rate_deg_s,
                                       accel_mps2=spec.max_accel_mps2)
        verdicts = _yield_to_give_way(sorted(verdicts, key=lambda x: x.t_start_s))
        verdicts = _giving_way_early(verdicts, v["track"], {k: t for k, t in tracks.items() if k != v["name"]},
                                     scenario.safe_distance_m, spec.speed_mps, spec.max_turn_rate_deg_s)
        limits = VesselLimits(spec.max_turn_rate_deg_s, spec.max_accel_mps2)
        t_m = manoeuvre_time_s(scenario.safe_distance_m, spec.speed_mps, spec.max_turn_rate_deg_s)
        out[v["name"]] = _joint_last_moment(verdicts, v["track"], tracks, scenario.safe_distance_m, t_m, limits)
    return out


def _joint_last_moment(verdicts: list[Verdict], own_track: list, tracks: dict, m: float, t_m: float,
                       limits: VesselLimits) -> list[Verdict]:
    """Rule 17(b) for several vessels together: a stand-on vessel that acted when her best full
    alteration could no longer clear all the vessels of the meetings then open
    (``kinematics.joint_escape_m``, from the true states of the sample before the action)
    acted when she had to."""
    times = np.asarray([r[0] for r in own_track], dtype=float)
    for x in verdicts:
        ok, detail = x.rules.get("rule 17", (True, ""))
        if ok or x.t_action_s is None or "before Rule 17" not in detail:
            continue
        k = max(0, int(np.searchsorted(times, x.t_action_s - 1e-9)) - 1)
        t = times[k]
        others = [d for d in verdicts if d.t_start_s <= t <= d.t_cpa_s]
        if len(others) < 2 or x not in others:
            continue
        k0 = int(np.searchsorted(times, max(d.t_start_s for d in others) - 1e-9))
        span = times[k0:k + 1]
        a = _resample(own_track, span)
        rows = [_resample(tracks[d.other], span) for d in others]
        best = np.array([joint_escape_m(KinematicState(a[i, 1], a[i, 2], a[i, 3], a[i, 4]), limits,
                                        [r[i, 1] for r in rows], [r[i, 2] for r in rows], [r[i, 3] for r in rows],
                                        [r[i, 4] for r in rows], HORIZON_MANOEUVRES * t_m) for i in range(len(span))])
        if len(best) and (best >= m).any() and best[-1] < MARGINS.last_moment * m:
            names = ", ".join(d.other for d in others)
            x.rules["rule 17"] = (True, f"acted at {x.t_action_s:.0f} s when no alteration could clear {names} "
                                        "together (Rule 17(b))")
    return verdicts


GIVE_WAY = (EncounterType.CROSSING_GIVE_WAY, EncounterType.HEAD_ON, EncounterType.OVERTAKING)


def _giving_way_early(verdicts: list[Verdict], own_track: list, tracks: dict, m: float, speed_mps: float,
                      turn_rate_deg_s: float) -> list[Verdict]:
    """A stand-on vessel that altered to keep out of the way of a third vessel before the judge's
    meeting with it began has not broken Rule 17 either. Rule 16 asks for early action, and an
    alteration made early enough opens the closest approach, so that meeting never begins and
    ``_yield_to_give_way`` has no meeting to excuse her by. (Found at sea: her tracker put a
    crosser from starboard a few metres nearer than the truth; she gave way at once, 9 s before
    the judge's meeting would have begun, and was judged to have left her stand-on course
    for nothing.)

    The third vessel counts when, at the sample before her action and from the true states, she
    was the give-way vessel to it (crossing from starboard, head-on or overtaking), it was on a
    collision course (closest approach under m, still ahead), and, had both held on, the judge's
    meeting with it would have begun within one manoeuvre time: the range under Eq. (14)'s
    reach. A vessel further off than that does not excuse leaving the course."""
    t_m = manoeuvre_time_s(m, speed_mps, turn_rate_deg_s)
    horizon = HORIZON_MANOEUVRES * t_m
    times = np.asarray([r[0] for r in own_track], dtype=float)
    for x in verdicts:
        ok, detail = x.rules.get("rule 17", (True, ""))
        if ok or x.t_action_s is None or detail != f"acted at {x.t_action_s:.0f} s before Rule 17 allowed it":
            continue
        k = max(0, int(np.searchsorted(times, x.t_action_s - 1e-9)) - 1)
        t = times[k:k + 1]
        a = _resample(own_track, t)[0]
        for name, track in tracks.items():
            if name == x.other:
                continue
            b = _resample(track, t)[0]
            kind = classify(a[1], a[2], a[3], a[4], b[1], b[2], b[3], b[4])
            if kind not in GIVE_WAY:
                continue
            rx, ry = b[1] - a[1], b[2] - a[2]
            (bve, bvn), (ave, avn) = velocity_en(b[3], b[4]), velocity_en(a[3], a[4])
            vx, vy = bve - ave, bvn - avn
            cpa, tcpa = (float(q) for q in cpa_tcpa(rx, ry, vx, vy))
            if not (cpa < m and tcpa > 0.0):
                continue
            tau = np.linspace(0.0, min(t_m, tcpa), 64)     # both holding on for up to one manoeuvre time
            ex, ey = rx + vx * tau, ry + vy * tau
            rng = np.hypot(ex, ey)
            closing = -(ex * vx + ey * vy) / np.where(rng > 0, rng, 1.0)
            if (rng < trigger_range_m(m, a[4], closing, horizon)).any():
                x.rules["rule 17"] = (True, f"acted at {x.t_action_s:.0f} s to keep out of the way of {name} "
                                            f"({kind}; closest approach {cpa:.0f} m ahead), early: that duty comes first")
                break
    return verdicts


def _yield_to_give_way(verdicts: list[Verdict]) -> list[Verdict]:
    """With several vessels about, one vessel's course cannot be kept for one and changed for
    another. A stand-on vessel that first altered while she was giving way to a third vessel
    (that meeting begun, its closest approach not yet passed), or while Rule 17 already let
    her act for a third vessel to which she also stood on, has not broken Rule 17 for this
    one. Her safe distance and her side are still judged. And a port turn made while Rule
    17(b) held for a vessel met sooner is no breach of a later meeting's side rule (Rule 2(b))."""
    stand_on = (str(EncounterType.CROSSING_STAND_ON), str(EncounterType.OVERTAKEN))

    def reason(d: Verdict, t: float) -> str | None:
        if d.type not in stand_on and d.t_start_s <= t <= d.t_cpa_s:
            return f"to keep out of the way of {d.other} ({d.type}): that duty comes first"
        if d.type in stand_on and d.t_allowed_s is not None and d.t_allowed_s <= t <= d.t_cpa_s:
            return f"when Rule 17 let her act for {d.other}"
        return None

    for x in verdicts:
        ok, detail = x.rules.get("rule 17", (True, ""))
        if ok or x.t_action_s is None or "before Rule 17" not in detail:
            continue
        why = next((r for d in verdicts if d is not x and (r := reason(d, x.t_action_s))), None)
        if why is not None:
            x.rules["rule 17"] = (True, f"acted at {x.t_action_s:.0f} s {why}")
    # Rule 2(b): a port turn made while Rule 17(b) held for a vessel met sooner (the own ship
    # alone had to avoid her, then) broke no side rule of a meeting whose closest approach
    # came later; whether she still passed the right way is judged as before
    for x in verdicts:
        ok, detail = x.rules.get("rules 13-15", (True, ""))
        if ok or x.t_port_s is None or detail != "turned to port":
            continue
        d = next((d for d in verdicts if d is not x and d.type in stand_on and d.t_must_s is not None
                  and d.t_must_s <= x.t_port_s <= d.t_cpa_s and d.t_cpa_s <= x.t_cpa_s), None)
        if d is not None:
            x.rules["rules 13-15"] = (True, f"turned to port at {x.t_port_s:.0f} s when Rule 17(b) made her "
                                            f"avoid {d.other} first (Rule 2(b))")
    return verdicts
