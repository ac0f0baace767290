"""``straight``: holds its course and speed and ignores everyone (a non-cooperating ship).

With a waypoint (a scripted ship: ``waypoints_m``, ``goal_m``) she steers straight for it, and
for the next once there, still ignoring everyone: a ship on her own route that alters where
her route turns, not where the traffic would have her."""

from __future__ import annotations

from collections.abc import Sequence

from usv_guidance.geometry import bearing_deg, velocity_en
from usv_guidance.messages import Move, OwnShip, Target
from usv_guidance.planners import register
from usv_guidance.planners.base import Planner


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
            done = self.arrived(own, goal_m)
            if done is not None:
                return done
            heading = float(bearing_deg(goal_m[0] - own.east_m, goal_m[1] - own.north_m))
        ve, vn = velocity_en(heading, cruise_speed_mps)
        dt = self.config.dt_s
        return Move(own.east_m + ve * dt, own.north_m + vn * dt, heading, cruise_speed_mps,
                    "global", HOLDING if heading == own.heading_deg else STEERING)


