"""Encounter life cycle: when avoidance starts (Eq. 14), what it is, when it ends.

For each target the own ship is in one of two states of Eq. (14):

* **global** (Target = 0): range x >= m + v*t, or no risk of collision;
* **local avoidance** (Target = 1): range x < m + v*t *and* the predicted closest
  approach (both vessels holding course and speed) is under the safe distance m
  and still ahead (TCPA > 0).

Choices beyond the paper, as a seaman would expect them:

* v in ``m + v*t`` is the larger of the own speed and the closing speed, so a fast
  target closing on a slow own ship is met as early as a fast own ship would be;
  t is ``lookahead_s`` (default 10 s).
* The risk test (CPA < m) keeps the boat from manoeuvring for a ship that will
  pass clear anyway.
* The encounter class and the own ship's course and speed are judged once, when
  the encounter starts, and kept until it ends: a give-way vessel stays give-way.
* The encounter ends when the range has opened past m (range > m and the
  closest approach has passed), as in the paper's Sec. 2.1, *and* the vessel is
  "past and clear" (Rule 13(d)): resuming the course to its waypoint would not
  bring the target under m again. Without that, an overtaking vessel that turns
  back toward its goal becomes a crossing vessel at close quarters.
* A target's known size (AIS dimensions) widens its safety domain: ranges and
  closest approaches are measured to its hull's edge (``Target.radius_m``).
* A stand-on vessel (crossing stand-on, overtaken) keeps course and speed; if the
  predicted closest approach is still under m within ``rule17_tcpa_s`` of it, the
  give-way vessel has not acted in time and the own ship acts by Rule 17:
  alter to starboard (Rule 17(c): never to port for a vessel on her own port side).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from usv_guidance.colregs import Action, EncounterType, classify, cpa_tcpa, planned_action
from usv_guidance.geometry import velocity_en
from usv_guidance.messages import EncounterEvent, OwnShip, Target


@dataclass(frozen=True)
class EncounterParams:
    safe_distance_m: float = 3.0   # the paper's m
    lookahead_s: float = 10.0      # the paper's t in Eq. (14)
    rule17_tcpa_s: float = 5.0     # stand-on acts when the close approach is this near in time

    def __post_init__(self) -> None:
        if not (self.safe_distance_m > 0 and self.lookahead_s >= 0 and self.rule17_tcpa_s >= 0):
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
    avoid_heading_deg: float | None = None   # the heading chosen to give way, held while it clears
    target_ref_cog_deg: float = 0.0          # the target's course and speed when the encounter started
    target_ref_sog_mps: float = 0.0


@dataclass(frozen=True)
class TargetGeometry:
    target: Target
    range_m: float
    cpa_m: float
    tcpa_s: float
    closing_mps: float


def target_geometry(own: OwnShip, target: Target) -> TargetGeometry:
    return targets_geometry(own, [target])[0]


def _geometry_arrays(own: OwnShip, targets: Sequence[Target]):
    te = np.fromiter((t.east_m for t in targets), float, len(targets))
    tn = np.fromiter((t.north_m for t in targets), float, len(targets))
    cog = np.radians(np.fromiter((t.cog_deg for t in targets), float, len(targets)))
    sog = np.fromiter((t.sog_mps for t in targets), float, len(targets))
    ove, ovn = velocity_en(own.heading_deg, own.speed_mps)
    rx, ry = te - own.east_m, tn - own.north_m
    vx, vy = sog * np.sin(cog) - ove, sog * np.cos(cog) - ovn
    rng = np.hypot(rx, ry)
    cpa, tcpa = cpa_tcpa(rx, ry, vx, vy)
    with np.errstate(invalid="ignore", divide="ignore"):
        closing = np.where(rng > 0, -(rx * vx + ry * vy) / np.where(rng > 0, rng, 1.0), 0.0)
    # a target's hull widens its safety domain: ranges are measured to its edge
    radius = np.fromiter((t.radius_m for t in targets), float, len(targets))
    return rng - radius, np.atleast_1d(cpa) - radius, np.atleast_1d(tcpa), closing


def targets_geometry(own: OwnShip, targets: Sequence[Target]) -> list[TargetGeometry]:
    """Range, closest approach and closing speed of every target at once (vectorised)."""
    if not targets:
        return []
    rng, cpa, tcpa, closing = _geometry_arrays(own, targets)
    return [TargetGeometry(t, float(r), float(c), float(tc), float(cl))
            for t, r, c, tc, cl in zip(targets, rng, cpa, tcpa, closing)]


class EncounterBook:
    """Keeps the own ship's open encounters, one per target id."""

    def __init__(self, params: EncounterParams) -> None:
        self.params = params
        self.open: dict[str, Encounter] = {}

    def reset(self) -> None:
        self.open.clear()

    def trigger_range_m(self, own_speed_mps: float, closing_mps: float) -> float:
        p = self.params
        # Eq. (14): local avoidance while m <= x < m + v*t (and below m, too late not to act)
        return p.safe_distance_m + max(own_speed_mps, closing_mps) * p.lookahead_s

    def update(
        self,
        own: OwnShip,
        targets: Sequence[Target],
        resume_heading_deg: float | None = None,
        resume_speed_mps: float | None = None,
    ) -> tuple[list[tuple[Encounter, TargetGeometry]], list[EncounterEvent]]:
        """Open, update and close encounters; ``resume_*`` is the course back to the waypoint."""
        p = self.params
        m = p.safe_distance_m
        events: list[EncounterEvent] = []
        active: list[tuple[Encounter, TargetGeometry]] = []
        seen = {t.target_id for t in targets}
        # cheap pre-filter: a target beyond m + (own speed + its speed) * t cannot trigger
        # Eq. (14) this step, whatever the geometry
        e0, n0, v0, reach = own.east_m, own.north_m, own.speed_mps, p.lookahead_s
        targets = [t for t in targets
                   if t.target_id in self.open or math.hypot(t.east_m - e0, t.north_m - n0) < m + (v0 + t.sog_mps) * reach]
        if targets:
            rng, cpa, tcpa, closing = _geometry_arrays(own, targets)
            trigger = m + np.maximum(own.speed_mps, closing) * p.lookahead_s
            # only targets in an encounter, or about to open one, need a closer look
            look = (cpa < m) & (tcpa > 0) & (rng < trigger)
            if self.open:
                look |= np.fromiter((t.target_id in self.open for t in targets), bool, len(targets))
            candidates = [TargetGeometry(targets[i], float(rng[i]), float(cpa[i]), float(tcpa[i]), float(closing[i]))
                          for i in np.flatnonzero(look)]
        else:
            candidates = []
        for geo in candidates:
            target = geo.target
            enc = self.open.get(target.target_id)
            if enc is None:  # Eq. (14) says local avoidance, and there is a risk of collision
                kind = classify(
                    own.east_m, own.north_m, own.heading_deg, own.speed_mps,
                    target.east_m, target.north_m, target.cog_deg, target.sog_mps,
                )
                enc = Encounter(target.target_id, kind, planned_action(kind), own.t_s, own.heading_deg, own.speed_mps,
                                target_ref_cog_deg=target.cog_deg, target_ref_sog_mps=target.sog_mps)
                self.open[target.target_id] = enc
                events.append(self._event(own.t_s, enc, geo, started=True))
            elif geo.range_m > m and geo.tcpa_s <= 0 and self._clear_to_resume(own, target, enc, resume_heading_deg, resume_speed_mps):
                events.append(self._event(own.t_s, enc, geo, started=False))
                del self.open[target.target_id]
                continue
            enc.range_m, enc.cpa_m, enc.tcpa_s = geo.range_m, geo.cpa_m, geo.tcpa_s
            if enc.action is Action.KEEP and geo.cpa_m < m and 0 < geo.tcpa_s <= p.rule17_tcpa_s:
                enc.action = Action.RULE17
                events.append(self._event(own.t_s, enc, geo, started=True))
            active.append((enc, geo))
        for gone in [k for k in self.open if k not in seen]:
            enc = self.open.pop(gone)
            events.append(
                EncounterEvent(own.t_s, gone, str(enc.type), "target lost", False, math.nan, math.nan, math.nan)
            )
        return active, events

    def _clear_to_resume(self, own: OwnShip, target: Target, enc: Encounter, heading_deg, speed_mps) -> bool:
        """Would the own ship, back on its course to the waypoint, stay beyond m from the
        target, whether the target holds its present course or goes back to the one it
        held when the encounter began (it is likely resuming too)?"""
        if heading_deg is None:
            return True
        resumed = OwnShip(own.east_m, own.north_m, heading_deg, own.speed_mps if speed_mps is None else speed_mps, own.t_s)
        for cog, sog in ((target.cog_deg, target.sog_mps), (enc.target_ref_cog_deg, enc.target_ref_sog_mps)):
            geo = target_geometry(resumed, Target(target.target_id, target.east_m, target.north_m, cog, sog))
            if geo.tcpa_s > 0 and geo.cpa_m < self.params.safe_distance_m:
                return False
        return True

    @staticmethod
    def _event(t_s: float, enc: Encounter, geo: TargetGeometry, *, started: bool) -> EncounterEvent:
        return EncounterEvent(
            t_s, enc.other, str(enc.type), str(enc.action), started, geo.range_m, geo.cpa_m, geo.tcpa_s
        )
