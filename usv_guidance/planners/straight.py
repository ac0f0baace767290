"""``straight``: holds its course and speed and ignores everyone (a non-cooperating ship).

With a waypoint (a scripted ship: ``waypoints_m``, ``goal_m``) she steers straight for it, and
for the next once there, still ignoring everyone: a ship on her own route that alters where
her route turns, not where the traffic would have her.

She is there within half a cell of it, or once it lies abaft her beam within one step's run
(ArduPilot Rover's "past the finish line"): one step's run may carry her over the point without
coming within half a cell of it, and steering for it again she would circle it (a model-scale
ship at 1.2 m/s, 1 m cells and 1 s steps, scripted to turn 40 deg, turned a full circle in 4 s
round the point and ran down the own ship where she had been: model random-1-0018 at sea)."""

from __future__ import annotations

import math
from collections.abc import Sequence

from usv_guidance.geometry import bearing_deg, velocity_en, wrap_deg_180
from usv_guidance.messages import Move, OwnShip, Target
from usv_guidance.planners import register
from usv_guidance.planners.base import Planner, arrival


def goal_beyond_m(point_m, heading_deg: float, speed_mps: float, run_s: float, nm_m: float) -> list[float]:
    """A goal for a scripted ship that sails on from ``point_m`` along ``heading_deg`` for the
    rest of a run: twice as far as she can sail in ``run_s`` and 10 "NM" (``nm_m``) more, off
    any scenario's waters -- never reached, and never drawn inside a plot as a goal."""
    far = 2.0 * speed_mps * run_s + 10.0 * nm_m
    rad = math.radians(heading_deg)
    return [point_m[0] + far * math.sin(rad), point_m[1] + far * math.cos(rad)]


HOLDING = "holding course and speed"
STEERING = "steering for her waypoint"


@register("straight")
class Straight(Planner):
    def plan(
        self,
        own: OwnShip,
        goal_m: tuple[float, float] | None,
        cruise_speed_mps: float,
        targets: Sequence[Target] = (),
    ) -> Move:
        heading = own.heading_deg
        if goal_m is not None:
            done = self.arrived(own, goal_m) or self._run_past(own, goal_m, cruise_speed_mps)
            if done is not None:
                return done
            heading = float(bearing_deg(goal_m[0] - own.east_m, goal_m[1] - own.north_m))
        ve, vn = velocity_en(heading, cruise_speed_mps)
        dt = self.config.dt_s
        return Move(own.east_m + ve * dt, own.north_m + vn * dt, heading, cruise_speed_mps,
                    "global", HOLDING if heading == own.heading_deg else STEERING)

    def _run_past(self, own: OwnShip, goal_m: tuple[float, float], cruise_speed_mps: float) -> Move | None:
        """Her waypoint abaft her beam within one step's run at her speed: she has run past it."""
        de, dn = goal_m[0] - own.east_m, goal_m[1] - own.north_m
        run_m = max(own.speed_mps, cruise_speed_mps) * self.config.dt_s
        if math.hypot(de, dn) > run_m:
            return None
        ahead = abs(wrap_deg_180(float(bearing_deg(de, dn)) - own.heading_deg)) < 90.0
        if ahead:
            return None
        return arrival(own, "ran past her waypoint")
