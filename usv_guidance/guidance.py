"""Guidance: Snapshot -> Setpoint. The one object that runs unchanged in the
daemon, the simulator and the tests.

It owns the mission progress (a list of waypoints in the local frame, each with
an optional speed for the leg to it and an optional hold once there) and one
planner; each ``step`` hands the planner the current leg's waypoint and returns
the setpoint to send. Waypoints count as reached within the planner's arrival
radius (half a cell), or within the waypoint's own acceptance radius where the mission
gives one (NAV_WAYPOINT param2, as Rover takes it; a boat told "within 5 m is there" does
not keep manoeuvring for the last metres), else within ``default_acceptance_m`` (the
autopilot's WP_RADIUS, when the daemon has read it). A hold (NAV_LOITER_TIME) keeps the
boat stopped there for its seconds of ``own.t_s``; an infinite hold (LOITER_UNLIM, RTL)
ends the mission.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from usv_guidance.messages import EncounterEvent, OwnShip, Target
from usv_guidance.planners.base import Planner


@dataclass(frozen=True)
class Snapshot:
    """Everything the guidance knows at one instant: the own ship and the tracked targets (a
    tuple of ``Target``, or a ``traffic.Traffic``: the same targets as arrays)."""

    own: OwnShip
    targets: Sequence[Target] = ()


@dataclass(frozen=True)
class Setpoint:
    heading_deg: float
    speed_mps: float
    mode: str                      # global | local | hold | arrived | stuck | blocked
    reason: str
    target_east_m: float
    target_north_m: float
    waypoint_index: int
    discrimination: bool = False
    events: tuple[EncounterEvent, ...] = field(default=())
    rule: str = ""                          # the rule or behaviour that decided (local mode)
    rule_target: str = ""                   # the vessel it is about
    predicted_cpa_m: float = float("nan")   # closest approach to the nearest vessel, as decided
    backing_out: bool = False               # backing out of the rocks' margin (``Move.backing_out``)


class Guidance:
    def __init__(self, planner: Planner, waypoints_m: Sequence[tuple[float, float]], cruise_speed_mps: float,
                 speeds_mps: Sequence[float | None] | None = None, holds_s: Sequence[float | None] | None = None,
                 acceptances_m: Sequence[float | None] | None = None) -> None:
        if cruise_speed_mps <= 0:
            raise ValueError("cruise_speed_mps must be positive")
        self.planner = planner
        self.waypoints_m = [tuple(map(float, w)) for w in waypoints_m]
        self.cruise_speed_mps = float(cruise_speed_mps)
        n = len(self.waypoints_m)
        self.speeds_mps = list(speeds_mps) if speeds_mps is not None else [None] * n
        self.holds_s = list(holds_s) if holds_s is not None else [None] * n
        self.acceptances_m = list(acceptances_m) if acceptances_m is not None else [None] * n
        if len(self.speeds_mps) != n or len(self.holds_s) != n or len(self.acceptances_m) != n:
            raise ValueError("speeds_mps, holds_s and acceptances_m must have one entry per waypoint")
        self.default_acceptance_m: float | None = None   # WP_RADIUS: for waypoints without their own
        self.index = 0
        self._hold_until: float | None = None

    @property
    def goal_m(self) -> tuple[float, float] | None:
        return self.waypoints_m[self.index] if self.index < len(self.waypoints_m) else None

    @property
    def finished(self) -> bool:
        return bool(self.waypoints_m) and self.index >= len(self.waypoints_m)

    def reset(self) -> None:
        self.index = 0
        self.planner.reset()

    def step(self, snapshot: Snapshot) -> Setpoint:
        events: list[EncounterEvent] = []
        own = snapshot.own
        while True:
            if self._hold_until is not None:  # holding at the waypoint just reached
                if own.t_s < self._hold_until:
                    goal = self.waypoints_m[self.index]
                    return Setpoint(own.heading_deg, 0.0, "hold", f"holding until t={self._hold_until:.0f} s",
                                    goal[0], goal[1], self.index, False, tuple(events))
                self._hold_until = None
                self.index += 1
                continue
            if self._within_acceptance(own):
                self._advance(own)
                continue
            speed = self.speeds_mps[self.index] if self.index < len(self.waypoints_m) else None
            move = self.planner.plan(own, self.goal_m, speed or self.cruise_speed_mps, snapshot.targets)
            events.extend(move.events)
            if move.mode == "arrived" and self.waypoints_m and self.index < len(self.waypoints_m):
                self._advance(own)
                if not self.finished:   # holding there, or on to the next
                    continue
            return Setpoint(move.heading_deg, move.speed_mps, move.mode, move.reason, move.target_east_m,
                            move.target_north_m, min(self.index, max(len(self.waypoints_m) - 1, 0)),
                            move.discrimination, tuple(events), move.rule, move.rule_target, move.predicted_cpa_m,
                            move.backing_out)

    def set_default_acceptance(self, radius_m: float | None) -> None:
        """The autopilot's WP_RADIUS: waypoints without a radius of their own count as reached within it."""
        self.default_acceptance_m = radius_m

    def _within_acceptance(self, own: OwnShip) -> bool:
        """Inside the current waypoint's acceptance radius: its own, else ``default_acceptance_m``
        (when either is known)."""
        if self.index >= len(self.waypoints_m) or self._hold_until is not None:
            return False
        radius = self.acceptances_m[self.index] or self.default_acceptance_m
        goal = self.waypoints_m[self.index]
        return bool(radius) and math.hypot(own.east_m - goal[0], own.north_m - goal[1]) <= radius

    def _advance(self, own: OwnShip) -> None:
        """The current waypoint is reached: hold there if asked, else take the next (the last one
        ends the mission)."""
        hold = self.holds_s[self.index]
        if hold is not None and hold != math.inf and hold > 0:
            self._hold_until = own.t_s + hold
        elif hold != math.inf and self.index < len(self.waypoints_m) - 1:
            self.index += 1
        else:
            self.index = len(self.waypoints_m)
