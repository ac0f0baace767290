"""What every behaviour sees at one decision: the candidates, their predicted outcomes, the
encounters, the safe distance and the timing. Behaviours read it and never change it."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
import math

import numpy as np

from usv_guidance.behaviours.prediction import Candidates, Prediction
from usv_guidance.colregs import Action, relative_bearing_deg
from usv_guidance.encounters import Encounter, TargetGeometry
from usv_guidance.geometry import wrap_deg_180
from usv_guidance.kinematics import VesselLimits
from usv_guidance.messages import OwnShip, Target
from usv_guidance.timing import Timing
from usv_guidance.traffic import Traffic
from usv_guidance.margins import MARGINS

KEEP_COURSE_DEG = 1.0      # a stand-on vessel's course is "kept" within this
PORT_TOLERANCE_DEG = 5.0   # a course more than this to port of a meeting's start is a port turn
NOT_UNDER_WAY_FRACTION = 0.05   # a vessel slower than this fraction of the own cruise speed lies stopped


class cached_property:
    """``functools.cached_property`` without its lock: Python 3.11's takes an RLock on every
    first read (about 2 us; a decision makes a dozen), and a Situation lives in one thread."""

    def __init__(self, fn) -> None:
        self.fn, self.name, self.__doc__ = fn, fn.__name__, fn.__doc__

    def __set_name__(self, owner, name: str) -> None:
        self.name = name

    def __get__(self, obj, owner=None):
        if obj is None:
            return self
        value = obj.__dict__[self.name] = self.fn(obj)
        return value


@dataclass(frozen=True)
class Situation:
    own: OwnShip
    cand: Candidates
    pred: Prediction
    targets: Sequence[Target]                                    # in the order of ``pred``'s target axis
    encounters: tuple[tuple[Encounter, TargetGeometry, int], ...]  # each with its index in ``targets``
    safe_distance_m: float
    timing: Timing
    nominal_heading_deg: float     # what the global (LSDA-APF) behaviour would steer without traffic
    cruise_mps: float
    previous: tuple[float, float] | None = None   # (heading_deg, speed factor) decided last step
    goal_m: tuple[float, float] | None = None     # the waypoint of this leg
    limits: VesselLimits | None = None            # the own hull's turn rate and acceleration
    held_side: int = 0    # the side of an alteration held now (+1 starboard, -1 port; ``steadiness``), 0: none

    def giving_way(self) -> bool:
        """The own ship is keeping out of the way of some vessel and cannot also keep a
        stand-on course (``_giving_way``; worked out once per decision)."""
        return self._giving_way

    @cached_property
    def _giving_way(self) -> bool:
        """The own ship is keeping out of the way of some vessel (a give-way, head-on or
        overtaking meeting whose closest approach is still ahead): then it cannot also keep
        its course and speed for a vessel it stands on for -- that duty comes second.

        Only where the two duties conflict: holding the course and speed of a stand-on
        meeting would bring her toward the vessel she gives way to (that closest approach
        ahead) under ``SafetyMargins.risk`` x m (what the safety behaviour counts as a risk), or onto a course to port of the one she held when a
        head-on or crossing meeting began (Rules 14/15). A stand-on course that keeps her
        clear of the give-way ship is kept: a risk found only on the course back to the
        waypoint is no reason to turn away from the course she stands on with. And a vessel
        just past her closest approach with the ship she gave way to is not free to take up
        a stand-on course to port that would bring her back closer than she passed (she
        would alternate between the two duties step by step). With no stand-on course to
        keep, any give-way meeting whose closest approach is ahead counts."""
        keep = np.zeros(len(self.cand.headings_deg), dtype=bool)
        for enc, _, _ in self.encounters:
            if enc.stand_on and enc.action is Action.KEEP:
                keep |= self.keeps(enc)
        m = MARGINS.risk * self.safe_distance_m
        for enc, geo, i in self.encounters:
            if enc.stand_on:
                continue
            sided = enc.type.sided
            if not keep.any():
                if geo.tcpa_s > 0 and not (sided and enc.past_cpa and geo.cpa_m >= enc.closest_m):
                    return True
                continue
            ahead = self.pred.tcpa_s[keep, i] > 0
            port = self.alteration_deg(enc)[keep] < -PORT_TOLERANCE_DEG
            cpa = self.pred.cpa_m[keep, i]
            if sided and enc.past_cpa:   # past her: only coming back closer to port breaks the side
                breaks = (cpa < m) | (port & (cpa < enc.closest_m))
            else:
                breaks = (cpa < m) | (port if sided else False)
            if bool((ahead & breaks).any()):
                return True
        return False

    def bound_to_keep(self, enc: Encounter) -> bool:
        """Rule 17(a)(i) holds her to the course and speed of ``enc``'s start: a stand-on
        meeting still at "keep", no give-way duty in the way (``giving_way``), no other
        stand-on meeting that already lets her act (``acting_for_another``), and that course
        still leads toward her waypoint. Once it has passed abeam of the waypoint she has
        arrived, in the ordinary practice of seamen (Rule 2): she slows and turns for her
        berth, and does not stand on past it. Worked out once per meeting and decision."""
        if not (enc.stand_on and enc.action is Action.KEEP):
            return False
        held = self._bound.get(id(enc))
        if held is not None and held[0] is enc:
            return held[1]
        bound = (not self.past_goal(enc.ref_heading_deg) and not self.acting_for_another()
                 and not self.giving_way())
        self._bound[id(enc)] = (enc, bound)
        return bound

    @cached_property
    def _bound(self) -> dict[int, tuple[Encounter, bool]]:
        return {}

    def acting_for_another(self) -> bool:
        """Rule 17(a)(ii) or (b) already lets her act for some stand-on meeting: an action
        allowed for one is allowed for all (one course cannot be kept for one ship and
        changed for another; the judge holds the same)."""
        return any(enc.stand_on and enc.action in (Action.RULE17_MAY, Action.RULE17_MUST)
                   for enc, _, _ in self.encounters)

    def past_goal(self, heading_deg: float) -> bool:
        """The course ``heading_deg`` from here no longer approaches the waypoint: it lies
        abeam or abaft."""
        if self.goal_m is None:
            return False
        rad = math.radians(heading_deg)
        de, dn = self.goal_m[0] - self.own.east_m, self.goal_m[1] - self.own.north_m
        return float(de * math.sin(rad) + dn * math.cos(rad)) <= 0.0

    def keeps(self, enc: Encounter) -> np.ndarray:
        """True for the candidates that hold the course and speed of ``enc``'s start (Rule 17(a)(i));
        worked out once per course and speed held (shared, not to be written: several behaviours ask)."""
        key = (enc.ref_heading_deg, enc.ref_speed_mps)
        keep = self._keeps.get(key)
        if keep is None:
            on_course = np.abs(self.alteration_deg(enc)) <= KEEP_COURSE_DEG
            same_speed = np.abs(self.cand.speeds_mps - enc.ref_speed_mps) <= 0.05 * max(enc.ref_speed_mps, 0.1)
            keep = self._keeps[key] = on_course & same_speed
        return keep

    @cached_property
    def _keeps(self) -> dict[tuple[float, float], np.ndarray]:
        return {}

    @cached_property
    def off_nominal_deg(self) -> np.ndarray:
        """[C] how far each candidate's course lies off the global behaviour's, either way (deg;
        shared, not to be written: the waypoint and grounding behaviours and the arbiter's reference ask)."""
        return np.abs(wrap_deg_180(self.cand.headings_deg - self.nominal_heading_deg))

    def alteration_deg(self, enc: Encounter) -> np.ndarray:
        """Each candidate's course relative to the course held when ``enc`` began (+ = starboard;
        worked out once per course held, shared, not to be written: several rules ask)."""
        alt = self._alterations.get(enc.ref_heading_deg)
        if alt is None:
            alt = wrap_deg_180(self.cand.headings_deg - enc.ref_heading_deg)
            self._alterations[enc.ref_heading_deg] = alt
        return alt

    @cached_property
    def _alterations(self) -> dict[float, np.ndarray]:
        return {}

    @staticmethod
    def on_port_side_at_start(enc: Encounter) -> bool:
        """The other vessel bore on the own port side when the meeting began (Rule 17(c)'s "a
        vessel on her own port side"): fixed for the meeting, as the judge takes it. The
        present bearing will not do -- a stand-on vessel turning away from a ship on her
        starboard quarter soon has her on the port quarter, and would then be told to turn
        back across her."""
        return enc.start_bearing_deg > 180.0

    def lies_stopped(self) -> np.ndarray:
        """[N] True for the targets slower than ``NOT_UNDER_WAY_FRACTION`` of the own cruise speed
        (``_stopped``; worked out once per decision)."""
        return self._stopped

    @cached_property
    def _stopped(self) -> np.ndarray:
        return Traffic.of(self.targets).sog_mps < NOT_UNDER_WAY_FRACTION * self.cruise_mps

    def forward_of_target_beam(self, index: int) -> bool:
        """The own ship bears less than 90 deg from the target's bow (from her course over ground)."""
        t = self.targets[index]
        rel = relative_bearing_deg(t.east_m, t.north_m, t.cog_deg, self.own.east_m, self.own.north_m)
        return rel < 90.0 or rel > 270.0
