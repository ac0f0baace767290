"""``straight``: holds its course and speed and ignores everyone (a non-cooperating ship)."""

from __future__ import annotations

from collections.abc import Sequence

from usv_guidance.geometry import velocity_en
from usv_guidance.messages import Move, OwnShip, Target
from usv_guidance.planners import register
from usv_guidance.planners.base import Planner


HOLDING = "holding course and speed"


@register("straight")
class Straight(Planner):
    def plan(
        self,
        own: OwnShip,
        goal_m: tuple[float, float] | None,
        cruise_speed_mps: float,
        targets: Sequence[Target] = (),
    ) -> Move:
        if goal_m is not None:
            done = self.arrived(own, goal_m)
            if done is not None:
                return done
        ve, vn = velocity_en(own.heading_deg, cruise_speed_mps)
        dt = self.config.dt_s
        return Move(own.east_m + ve * dt, own.north_m + vn * dt, own.heading_deg, cruise_speed_mps,
                    "global", HOLDING)


