"""The encounter state machine: when avoidance starts (Eq. 14), what the meeting is, when it ends.

One encounter per target per meeting. Its life cycle::

    (none) --risk--> open --past and clear for clear_s--> closed --risk again within
                      |                                           the horizon--> re-opened
                      +-- stand-on only: keep --> rule 17(a)(ii) --> rule 17(b)

* **Opening** (Eq. 14 = 1): range x < m + v*t, where v is the larger of the own speed
  and the closing speed (a fast target closing on a slow own ship is met as early as a
  fast own ship would be) and t is the horizon of ``timing`` (3 manoeuvre times unless
  overridden), *and* a risk of collision exists: the predicted closest approach (both
  holding course and speed; the own ship stopping at its waypoint if it lies within the
  horizon) is under m and still ahead -- on her present course and speed, or on the
  course back to her waypoint at her cruise speed, which she is about to take (a boat
  slowed down for one ship must not speed up into the next). A ship that will pass clear
  is no encounter.
* **The class is fixed when the risk first exists** and kept, with the own course and
  speed of that moment, until the encounter ends (Rule 13(d) for overtaking; the same for
  crossing and head-on): a give-way vessel stays give-way, an overtaking one overtaking.
* **Closing** needs "past and clear", held for ``clear_s`` seconds: the closest approach
  has passed, the range exceeds ``SafetyMargins.clear_range`` x m, and resuming the course to the
  waypoint -- the turn the hull would really make, at its turn rate -- would keep the target
  beyond ``SafetyMargins.clear_cpa`` x m over the prediction horizon, whether it holds its
  present course or goes back to the one it held when the meeting began. The factors
  above 1 are the hysteresis against the opening test (CPA < m): no flicker at m.
  A head-on or crossing give-way vessel, which Rules 14 and 15 keep off port turns until
  the other is past, is past only once the other is also abaft her beam (``abaft_beam``):
  turning back toward the goal while she is still forward of the beam is how a boat
  breaks them (or once she is out of Eq. (14)'s reach, ``m + (v + v_target) * t``: a ship
  that crossed ahead and sails on away may never come abaft the beam). A crossing she stands
  on in, or a head-on meeting, whose other vessel has turned ``GEOMETRY_GONE_DEG`` (30, Rule
  8's readily apparent alteration) or more to port since it began -- against her rule -- and
  with which no risk remains on the courses both now
  hold (a closest approach beyond ``clear_cpa`` x m, or passed), is over without being
  passed once the way back is clear: its geometry is gone, and a new risk with her is a new
  meeting, classed afresh (the sea's wrong-way turns left a stand-on vessel bound to a
  crossing, and off every port turn, while the other sailed on beside her). The way back is
  then checked against her present course only, and a closed meeting whose geometry has gone
  does not re-open: a risk with her is a new meeting.
  A tracked target (``Target.fixed_s``: her latest report's time) is past and clear only on
  a report made since the test first held: no stand-down, no return to course and no return
  to speed on a picture older than that -- she waits for a fresh report that shows it. A
  ship that turned toward her after her last report is not seen to be clear (issue 29: a
  stand-on vessel resumed on a report 25 s old while the other had turned toward her).
* **Re-opening**: a risk with the same target before she has left Eq. (14)'s reach
  (``m + (v + v_target) * t``) after the close is the same meeting; it counts only if the
  way back to the waypoint, flown as the hull turns, would bring her under m (the close
  asked for 1.1 m: hysteresis), not because the bow sweeps across her during the turn: the encounter re-opens with its class (an overtaking vessel that turns
  back toward its goal does not become a crossing vessel). Re-openings are counted.
* **Rule 17 stages** of a stand-on vessel (crossing stand-on, overtaken), with the closest
  approach still under m: (a)(ii) once the give-way vessel has been watched for
  ``give_way_grace_s`` and has held her course and speed (``NOT_ACTING_*``) and the
  closest approach is within ``rule17_may_s``; (b) within ``rule17_must_s`` (in time, or
  in range: ``m + v_close * rule17_must_s``) if she is still not acting, and with the
  closest approach within ``FINAL_FRACTION`` of it whatever she does -- a give-way vessel that is plainly
  manoeuvring may still avoid the collision alone until then. A stage once reached is
  kept until the encounter ends. (b) also holds from the moment the hull's own best full
  alteration, which once opened the closest approach to m, can no longer open it to 1.25 m
  (``SafetyMargins.last_moment``), to this vessel alone or to all the vessels on collision courses
  together (two ships closing from both quarters).
* A target's known size (AIS dimensions) widens its safety domain: ranges and closest
  approaches are measured to its hull's edge (``Target.radius_m``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from usv_guidance.colregs import (Action, EncounterType, classify, is_stand_on, planned_action,
                                  relative_bearing_deg)
from usv_guidance.geometry import velocity_en, wrap_deg_180
from usv_guidance import kernels
from usv_guidance.kinematics import KinematicState, VesselLimits, escape_cpa_m, joint_escape_m, predict_tracks
from usv_guidance.messages import EncounterEvent, OwnShip, Target
from usv_guidance.timing import Timing
from usv_guidance.traffic import Traffic
from usv_guidance.margins import MARGINS

NOT_ACTING_COURSE_DEG = 5.0        # a give-way vessel whose course changed by less has not altered
NOT_ACTING_SPEED_FRACTION = 0.1    # ... nor changed speed by more than this fraction
GEOMETRY_GONE_DEG = 30.0           # the other's course this far off its start: the meeting's geometry is gone
RESUME_SAMPLES = 60               # samples of the resume turn over the prediction horizon
FINAL_FRACTION = 0.5               # Rule 17(b) whatever the give-way vessel does, this far into the must time


@dataclass(frozen=True)
class EncounterParams:
    """The safe distance m and optional overrides of the derived times (``timing``)."""

    safe_distance_m: float = 3.0            # the paper's m
    lookahead_s: float | None = None        # Eq. (14)'s t; None: 3 manoeuvre times
    rule17_may_tcpa_s: float | None = None  # Rule 17(a)(ii); None: 2 manoeuvre times
    rule17_must_tcpa_s: float | None = None  # Rule 17(b); None: 1.25 manoeuvre times

    def __post_init__(self) -> None:
        times = (self.lookahead_s, self.rule17_may_tcpa_s, self.rule17_must_tcpa_s)
        if not (self.safe_distance_m > 0 and all(t is None or t >= 0 for t in times)):
            raise ValueError("safe distance must be positive and times non-negative")


@dataclass
class Encounter:
    other: str
    type: EncounterType
    action: Action
    t_start_s: float
    ref_heading_deg: float      # own heading when the encounter started
    ref_speed_mps: float        # own speed when the encounter started
    range_m: float = math.inf
    cpa_m: float = math.inf
    tcpa_s: float = 0.0
    target_ref_cog_deg: float = 0.0          # the target's course and speed when the encounter started
    target_ref_sog_mps: float = 0.0
    clear_since_s: float | None = None       # past and clear since then
    could_escape: bool = False               # the own ship's best alteration has opened m at some time
    closest_m: float = math.inf              # the smallest range of the meeting so far
    past_cpa: bool = False                   # the closest approach has passed once (latched)
    start_bearing_deg: float = math.nan      # the target's relative bearing from the course held at the start

    @property
    def stand_on(self) -> bool:
        return is_stand_on(self.type)

    @property
    def passed(self) -> bool:
        return self.tcpa_s <= 0


@dataclass(frozen=True)
class TargetGeometry:
    target: Target
    range_m: float
    cpa_m: float
    tcpa_s: float
    closing_mps: float
    planned: bool = False      # the risk is on the course back to the waypoint, not the present one


def _geometry_arrays(own: OwnShip, targets: Sequence[Target], t_stop_s: float = math.inf):
    """Range and closest approach (to the edge of each target's hull: it widens her safety
    domain), its time and the closing speed of every target (``kernels.target_geometry``)."""
    tr = Traffic.of(targets)
    ove, ovn = velocity_en(own.heading_deg, own.speed_mps)
    return kernels.target_geometry(tr.east_m, tr.north_m, tr.cog_deg, tr.sog_mps, tr.radius_m,
                                   own.east_m, own.north_m, ove, ovn, t_stop_s)


def target_geometry(own: OwnShip, target: Target) -> TargetGeometry:
    return targets_geometry(own, [target])[0]


def targets_geometry(own: OwnShip, targets: Sequence[Target]) -> list[TargetGeometry]:
    """Range, closest approach and closing speed of every target at once (vectorised)."""
    if not targets:
        return []
    rng, cpa, tcpa, closing = _geometry_arrays(own, targets)
    return [TargetGeometry(t, float(r), float(c), float(tc), float(cl))
            for t, r, c, tc, cl in zip(targets, rng, cpa, tcpa, closing)]


def _stop_time_s(own: OwnShip, goal_m, horizon_s: float) -> float:
    """When the own ship, at her speed, stops at her waypoint; inf beyond the horizon."""
    if goal_m is None or own.speed_mps <= 1e-6:
        return math.inf
    t = math.hypot(goal_m[0] - own.east_m, goal_m[1] - own.north_m) / own.speed_mps
    return t if t <= horizon_s else math.inf


def trigger_range_m(safe_distance_m, own_speed_mps, closing_mps, horizon_s):
    """Eq. (14)'s m + v*t with v the larger of the own and the closing speed (vectorised)."""
    # Eq. (14): local avoidance while m <= x < m + v*t (and below m, too late not to act)
    if isinstance(own_speed_mps, (int, float)) and isinstance(closing_mps, (int, float)):
        # one target (the screening of every target, every step): plain floats, np.maximum's
        # answer (a NaN of either wins)
        if own_speed_mps != own_speed_mps or closing_mps != closing_mps:
            return math.nan
        return safe_distance_m + max(own_speed_mps, closing_mps) * horizon_s
    return safe_distance_m + np.maximum(own_speed_mps, closing_mps) * horizon_s


class EncounterBook:
    """Keeps the own ship's encounters, one per target per meeting (see the module docstring)."""

    def __init__(self, params: EncounterParams) -> None:
        self.params = params
        self.open: dict[str, Encounter] = {}
        self.closed: dict[str, tuple[Encounter, float]] = {}   # target id -> (encounter, t closed)
        self.reopenings = 0
        self._joint_could_escape: frozenset = frozenset()  # the vessels one alteration has cleared together

    def reset(self) -> None:
        self.open.clear()
        self.closed.clear()
        self.reopenings = 0
        self._joint_could_escape = frozenset()

    def update(
        self,
        own: OwnShip,
        targets: Sequence[Target],
        timing: Timing,
        resume_heading_deg: float | None = None,
        resume_speed_mps: float | None = None,
        goal_m: tuple[float, float] | None = None,
        limits: VesselLimits | None = None,
    ) -> tuple[list[tuple[Encounter, TargetGeometry]], list[EncounterEvent]]:
        """Open, update, escalate and close encounters; ``resume_*`` is the course back to the
        waypoint ``goal_m`` (where the own ship will stop); ``limits`` let the resume be judged
        as the hull would fly it, turning at its rate (without them: an instant turn)."""
        m = self.params.safe_distance_m
        horizon = timing.horizon_s
        events: list[EncounterEvent] = []
        active: list[tuple[Encounter, TargetGeometry]] = []
        traffic = Traffic.of(targets)
        # the motion the own ship is about to make: back on the course to her waypoint
        planned = None
        if resume_heading_deg is not None:
            planned = OwnShip(own.east_m, own.north_m, resume_heading_deg,
                              own.speed_mps if resume_speed_mps is None else resume_speed_mps, own.t_s)
        # cheap pre-filter: a target beyond m + (own speed + its speed) * t cannot trigger
        # Eq. (14) this step, whatever the geometry
        e0, n0 = own.east_m, own.north_m
        v0 = max(own.speed_mps, planned.speed_mps if planned else 0.0)
        if traffic:   # every target at once, as arrays: with 200 AIS tracks this runs 200 times a step
            near = kernels.trigger_screen(traffic.east_m, traffic.north_m, traffic.sog_mps, e0, n0, v0, m, horizon)
            if self.open:
                near |= np.fromiter((tid in self.open for tid in traffic.ids), bool, len(traffic))
            targets = traffic.take(np.flatnonzero(near))   # a Target is made only for those looked at
        else:
            targets = traffic
        candidates: list[TargetGeometry] = []
        if targets:
            # Eq. (14) on the course she is on, and on the one she is about to take: a risk there is a risk too
            ove, ovn = velocity_en(own.heading_deg, own.speed_mps)
            course = None
            if planned is not None:
                pve, pvn = velocity_en(planned.heading_deg, planned.speed_mps)
                course = (pve, pvn, _stop_time_s(planned, goal_m, horizon), planned.speed_mps)
            rng, cpa, tcpa, closing, look, on_plan = kernels.encounter_screen(
                (targets.east_m, targets.north_m, targets.cog_deg, targets.sog_mps, targets.radius_m),
                (e0, n0, ove, ovn, _stop_time_s(own, goal_m, horizon), own.speed_mps), course, m, horizon)
            # only targets in an encounter, or about to open one, need a closer look
            if self.open:
                look |= np.fromiter((tid in self.open for tid in targets.ids), bool, len(targets))
            candidates = [TargetGeometry(targets[i], float(rng[i]), float(cpa[i]), float(tcpa[i]), float(closing[i]),
                                         bool(on_plan[i]))
                          for i in np.flatnonzero(look)]
        for geo in candidates:
            target = geo.target
            enc = self.open.get(target.target_id)
            if enc is None:
                closed = self.closed.get(target.target_id)
                if closed is not None and geometry_gone(target, closed[0]):
                    del self.closed[target.target_id]   # not that meeting again: a new one, classed afresh
                    closed = None
                # a closed meeting re-opens only if the way back to the waypoint, flown as the
                # hull turns, would bring her under m (under the closing margin: hysteresis)
                if closed is not None and self._resume_clear(own, target, closed[0], resume_heading_deg,
                                                             resume_speed_mps, limits, timing.prediction_s, 1.0):
                    continue
                enc = self._open(own, target, geo, horizon, events, planned)
            enc.range_m, enc.cpa_m, enc.tcpa_s = geo.range_m, geo.cpa_m, geo.tcpa_s
            enc.closest_m = min(enc.closest_m, geo.range_m)
            enc.past_cpa = enc.past_cpa or geo.tcpa_s <= 0
            if self._past_and_clear(own, target, enc, geo, resume_heading_deg, resume_speed_mps, limits,
                                    timing.prediction_s, timing.horizon_s):
                if enc.clear_since_s is None:
                    enc.clear_since_s = own.t_s
                # past and clear for one alteration's time, and shown so by a report made since
                # it began (a tracked target's picture is only as new as her latest report)
                if own.t_s - enc.clear_since_s >= timing.clear_s - 1e-9 and (
                        target.fixed_s is None or target.fixed_s >= enc.clear_since_s):
                    events.append(self._event(own.t_s, enc, geo, "end"))
                    del self.open[target.target_id]
                    self.closed[target.target_id] = (enc, own.t_s)
                    continue
            else:
                enc.clear_since_s = None
            self._rule17(own, target, enc, geo, timing, events, limits)
            active.append((enc, geo))
        self._joint_last_moment(own, active, limits, timing, events)
        seen = set(traffic.ids) if self.open else ()
        for gone in [k for k in self.open if k not in seen]:
            enc = self.open.pop(gone)
            events.append(EncounterEvent(own.t_s, gone, str(enc.type), "target lost", "end", math.nan, math.nan, math.nan))
        # a closed meeting is over once the target is out of Eq. (14)'s reach even on a collision
        # course (Rule 13(d): "finally past and clear"), or no longer tracked
        where = {tid: k for k, tid in enumerate(targets.ids)} if self.closed else {}
        for old in list(self.closed):
            t = targets[where[old]] if old in where else None
            if t is None or math.hypot(t.east_m - e0, t.north_m - n0) > trigger_range_m(m, v0, v0 + t.sog_mps, horizon):
                del self.closed[old]
        return active, events

    def _open(self, own: OwnShip, target: Target, geo: TargetGeometry, horizon_s: float, events,
              planned: OwnShip | None = None) -> Encounter:
        previous = self.closed.pop(target.target_id, None)
        if previous is not None:  # the same meeting again: same class, counted
            enc = previous[0]
            enc.clear_since_s = None
            self.reopenings += 1
            self.open[target.target_id] = enc
            events.append(self._event(own.t_s, enc, geo, "reopen"))
            return enc
        # the course and speed she is on: the way back to her waypoint when the risk lies
        # there (she is about to take it; the meeting is classed from it, and a stand-on
        # vessel keeps it, not the heading she happens to be sweeping through on her way back)
        ref = planned if geo.planned and planned is not None else own
        heading, speed = ref.heading_deg, ref.speed_mps
        kind = classify(own.east_m, own.north_m, heading, speed, target.east_m, target.north_m, target.cog_deg,
                        target.sog_mps)
        kept = self._course_kept(heading, speed) if is_stand_on(kind) else None
        if kept is not None:   # one course is kept for every vessel she stands on for
            heading, speed = kept.ref_heading_deg, kept.ref_speed_mps
            kind = classify(own.east_m, own.north_m, heading, speed, target.east_m, target.north_m, target.cog_deg,
                            target.sog_mps)
        enc = Encounter(target.target_id, kind, planned_action(kind), own.t_s, heading, speed,
                        target_ref_cog_deg=target.cog_deg, target_ref_sog_mps=target.sog_mps,
                        start_bearing_deg=relative_bearing_deg(own.east_m, own.north_m, heading,
                                                               target.east_m, target.north_m))
        self.open[target.target_id] = enc
        events.append(self._event(own.t_s, enc, geo, "start"))
        return enc

    def _course_kept(self, heading_deg: float, speed_mps: float) -> Encounter | None:
        """The open stand-on meeting whose course and speed she is keeping (Rule 17(a)(i)), if her
        course and speed are still that meeting's start within what counts as holding on
        (``NOT_ACTING_COURSE_DEG``, ``NOT_ACTING_SPEED_FRACTION``): a second vessel she stands on for
        is kept by the same course, not by the heading her hull happens to show a step later. (At
        sea a hull yawing a degree off her command opened a second meeting 1.1 deg from the first,
        no course kept both, and she left her course for one of them.)"""
        for enc in self.open.values():
            if (enc.stand_on and enc.action is Action.KEEP and not enc.passed
                    and abs(wrap_deg_180(heading_deg - enc.ref_heading_deg)) < NOT_ACTING_COURSE_DEG
                    and abs(speed_mps - enc.ref_speed_mps) <= NOT_ACTING_SPEED_FRACTION * max(enc.ref_speed_mps, 0.1)):
                return enc
        return None

    def _rule17(self, own: OwnShip, target: Target, enc: Encounter, geo: TargetGeometry, timing: Timing, events,
                limits: VesselLimits | None = None) -> None:
        """Escalate a stand-on vessel through Rule 17's stages (never back)."""
        if not enc.stand_on or enc.action is Action.RULE17_MUST or enc.passed:
            return
        m = self.params.safe_distance_m
        if geo.cpa_m >= m:
            return
        watched = own.t_s - enc.t_start_s >= timing.give_way_grace_s - 1e-9
        idle = watched and not_acting(target, enc)

        def within(t_s: float) -> bool:
            return geo.tcpa_s <= t_s or geo.range_m <= trigger_range_m(m, 0.0, geo.closing_mps, t_s)

        if (geo.tcpa_s <= FINAL_FRACTION * timing.rule17_must_s or (idle and within(timing.rule17_must_s))
                or self._last_moment(own, target, enc, limits, timing)):
            enc.action = Action.RULE17_MUST
            events.append(self._event(own.t_s, enc, geo, "rule17"))
        elif enc.action is Action.KEEP and idle and geo.tcpa_s <= timing.rule17_may_s:
            enc.action = Action.RULE17_MAY
            events.append(self._event(own.t_s, enc, geo, "rule17"))

    def _last_moment(self, own: OwnShip, target: Target, enc: Encounter, limits: VesselLimits | None,
                     timing: Timing) -> bool:
        """Rule 17(b) by the hull's own ability: the best full alteration begun now no longer
        opens the closest approach to ``SafetyMargins.last_moment`` x m (``kinematics.escape_cpa_m``),
        where it once opened at least m. A vessel that never could (slow, or met late) has no
        such moment to keep: the give-way vessel is the one able to act, and Rule 17(b) waits
        for its time thresholds."""
        if limits is None:
            return False
        m = self.params.safe_distance_m
        state = KinematicState(own.east_m, own.north_m, own.heading_deg, own.speed_mps)
        best = float(escape_cpa_m(state, limits, target.east_m, target.north_m, target.cog_deg, target.sog_mps,
                                  timing.prediction_s, target.radius_m)[0])
        enc.could_escape = enc.could_escape or best >= m
        return enc.could_escape and best < MARGINS.last_moment * m

    def _joint_last_moment(self, own: OwnShip, active, limits: VesselLimits | None, timing: Timing, events) -> None:
        """Rule 17(b) for several vessels at once: with two or more on collision courses, the
        best full alteration must clear them all together (``kinematics.joint_escape_m``); once
        it no longer opens ``SafetyMargins.last_moment`` x m, every stand-on meeting among them must act."""
        m = self.params.safe_distance_m
        risky = [(enc, geo) for enc, geo in active if geo.cpa_m < m and geo.tcpa_s > 0]
        waiting = [(enc, geo) for enc, geo in risky
                   if enc.stand_on and not enc.passed and enc.action is not Action.RULE17_MUST]
        if limits is None or len(risky) < 2 or not waiting:
            self._joint_could_escape = frozenset()
            return
        ts = [geo.target for _, geo in risky]
        ids = frozenset(t.target_id for t in ts)
        state = KinematicState(own.east_m, own.north_m, own.heading_deg, own.speed_mps)
        best = joint_escape_m(state, limits, [t.east_m for t in ts], [t.north_m for t in ts], [t.cog_deg for t in ts],
                              [t.sog_mps for t in ts], timing.prediction_s, [t.radius_m for t in ts])
        if best >= m:
            self._joint_could_escape = ids
        if ids == self._joint_could_escape and best < MARGINS.last_moment * m:
            for enc, geo in waiting:
                enc.action = Action.RULE17_MUST
                events.append(self._event(own.t_s, enc, geo, "rule17"))

    def _past_and_clear(self, own: OwnShip, target: Target, enc: Encounter, geo: TargetGeometry,
                        heading_deg, speed_mps, limits: VesselLimits | None = None, horizon_s: float = 0.0,
                        reach_horizon_s: float = 0.0) -> bool:
        """Passed, opening beyond the range margin, and resuming the course to the waypoint keeps
        the target beyond the CPA margin, whether it holds its present course or goes back to
        the one it held when the encounter began (it is likely resuming too). With the hull's
        ``limits`` the resume is the turn it would really make, sampled over ``horizon_s``."""
        m = self.params.safe_distance_m
        if geo.range_m <= MARGINS.clear_range * m:
            return False
        # the other vessel has altered course so far since the meeting began that its geometry is
        # gone (at sea: a ship that turned 70 deg away and sailed on beside her kept a stand-on
        # vessel "in" a crossing, and off every port turn, for 230 s): with no risk left on the
        # courses both now hold, it is over once the way back is clear, passed or not
        gone = geometry_gone(target, enc) and not (geo.tcpa_s > 0 and geo.cpa_m < MARGINS.clear_cpa * m)
        if geo.tcpa_s > 0 and not gone:
            return False
        # Rules 14 and 15 forbid the port turn until she is past: abaft the own beam -- or gone
        # out of Eq. (14)'s reach even on a collision course (a ship that crossed ahead and
        # sails on away in much the own direction may never come abaft the beam)
        if (enc.type.sided and not gone and not abaft_beam(own, target)
                and geo.range_m <= trigger_range_m(self.params.safe_distance_m, own.speed_mps,
                                                   own.speed_mps + target.sog_mps, reach_horizon_s)):
            return False
        return self._resume_clear(own, target, enc, heading_deg, speed_mps, limits, horizon_s, MARGINS.clear_cpa,
                                  resuming=not gone)

    def _resume_clear(self, own: OwnShip, target: Target, enc: Encounter, heading_deg, speed_mps,
                      limits: VesselLimits | None, horizon_s: float, factor: float, resuming: bool = True) -> bool:
        """Resuming the course to the waypoint keeps the target beyond ``factor`` x m, whether she
        holds her course or (``resuming``) goes back to the one of the meeting's start -- not
        asked of a vessel whose new course has made the meeting's geometry go: should she go
        back to the old one, that is a new risk, and a new meeting."""
        m = factor * self.params.safe_distance_m
        if heading_deg is None:
            return True
        speed = own.speed_mps if speed_mps is None else speed_mps
        courses = ((target.cog_deg, target.sog_mps),) + (
            ((enc.target_ref_cog_deg, enc.target_ref_sog_mps),) if resuming else ())
        if limits is not None and horizon_s > 0:
            state = KinematicState(own.east_m, own.north_m, own.heading_deg, own.speed_mps)
            t, east, north = predict_tracks(state, [heading_deg], [speed], limits, horizon_s, RESUME_SAMPLES)
            for cog, sog in courses:
                ve, vn = velocity_en(cog, sog)
                d = np.hypot(east[0] - (target.east_m + ve * t), north[0] - (target.north_m + vn * t))
                if d.min() - target.radius_m < m:
                    return False
            return True
        resumed = OwnShip(own.east_m, own.north_m, heading_deg, speed, own.t_s)
        for cog, sog in courses:
            g = target_geometry(resumed, Target(target.target_id, target.east_m, target.north_m, cog, sog,
                                                radius_m=target.radius_m))
            if g.tcpa_s > 0 and g.cpa_m < m:
                return False
        return True

    @staticmethod
    def _event(t_s: float, enc: Encounter, geo: TargetGeometry, kind: str) -> EncounterEvent:
        return EncounterEvent(t_s, enc.other, str(enc.type), str(enc.action), kind, geo.range_m, geo.cpa_m, geo.tcpa_s)


def abaft_beam(own: OwnShip, target: Target) -> bool:
    """The target bears more than 90 deg from the own bow: the passing has happened."""
    rel = relative_bearing_deg(own.east_m, own.north_m, own.heading_deg, target.east_m, target.north_m)
    return 90.0 < rel < 270.0


def geometry_gone(target: Target, enc: Encounter) -> bool:
    """The other vessel has turned ``GEOMETRY_GONE_DEG`` or more to port since the meeting began,
    against her rule -- the give-way vessel of a crossing from the own port side (Rule 15: she
    passes astern, to starboard), or the other of a head-on meeting (Rule 14): the geometry it
    was classed by is gone. Not for lawful turns: a give-way vessel's turn to starboard is her
    avoidance, to be seen through (in still water, ending the meeting on it released the
    stand-on vessel early: random usv still 96.3 -> 95.0 % compliant); nor where the other
    stands on (her turn is Rule 17(b)'s, whichever way), nor in an overtaking (either side)."""
    if enc.type not in (EncounterType.CROSSING_STAND_ON, EncounterType.HEAD_ON):
        return False
    return wrap_deg_180(target.cog_deg - enc.target_ref_cog_deg) <= -GEOMETRY_GONE_DEG


def not_acting(target: Target, enc: Encounter) -> bool:
    """The other vessel holds the course and speed she had when the encounter began."""
    course = abs(wrap_deg_180(target.cog_deg - enc.target_ref_cog_deg))
    speed = abs(target.sog_mps - enc.target_ref_sog_mps)
    return course < NOT_ACTING_COURSE_DEG and speed <= NOT_ACTING_SPEED_FRACTION * max(enc.target_ref_sog_mps, 0.1)
