"""Guidance: Snapshot -> Setpoint. The one object that runs unchanged in the
daemon, the simulator and the tests.

It owns the mission progress (a list of waypoints in the local frame) and one
planner; each ``step`` hands the planner the current leg's waypoint and returns
the setpoint to send. Intermediate waypoints count as reached within the
planner's arrival radius (half a cell), like the final one.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from usv_guidance.messages import EncounterEvent, OwnShip, Target
from usv_guidance.planners.base import Planner


@dataclass(frozen=True)
class Snapshot:
    """Everything the guidance knows at one instant: the own ship and the tracked targets."""

    own: OwnShip
    targets: tuple[Target, ...] = ()


@dataclass(frozen=True)
class Setpoint:
    heading_deg: float
    speed_mps: float
    mode: str                      # global | local | arrived | stuck | blocked
    reason: str
    target_east_m: float
    target_north_m: float
    waypoint_index: int
    discrimination: bool = False
    events: tuple[EncounterEvent, ...] = field(default=())


class Guidance:
    def __init__(self, planner: Planner, waypoints_m: Sequence[tuple[float, float]], cruise_speed_mps: float) -> None:
        if cruise_speed_mps <= 0:
            raise ValueError("cruise_speed_mps must be positive")
        self.planner = planner
        self.waypoints_m = [tuple(map(float, w)) for w in waypoints_m]
        self.cruise_speed_mps = float(cruise_speed_mps)
        self.index = 0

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
        while True:
            move = self.planner.plan(snapshot.own, self.goal_m, self.cruise_speed_mps, snapshot.targets)
            events.extend(move.events)
            last = self.index >= len(self.waypoints_m) - 1
            if move.mode == "arrived" and self.waypoints_m and not last:
                self.index += 1
                continue
            if move.mode == "arrived" and self.waypoints_m:
                self.index = len(self.waypoints_m)
            return Setpoint(move.heading_deg, move.speed_mps, move.mode, move.reason, move.target_east_m,
                            move.target_north_m, min(self.index, max(len(self.waypoints_m) - 1, 0)),
                            move.discrimination, tuple(events))
