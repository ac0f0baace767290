"""The waypoint behaviour: the global (LSDA-APF descent) mode's wish, as an objective.

Without traffic the vessel steers what the potential field descends to (``nominal``) at its
cruise speed. Among manoeuvres, the one closer to that wins:
``W_COURSE * |course - nominal| / 90 deg + W_SPEED * (1 - speed factor)``: a 90 deg
deviation costs as much as half a stop -- a seaman alters course before he stops.

Within the horizon's reach of the waypoint (distance d0 < cruise speed x horizon) speed no
longer measures progress; the distance left does. The speed term becomes
``W_SPEED * d_end / d0`` with d_end the predicted distance to the waypoint at the end of the
horizon: stopping costs as much as before, sailing away costs more than stopping. A boat
whose goal traffic is about to pass over waits near it instead of sailing past it. Only
traffic under way can clear the goal: with every nearby vessel lying stopped
(``Situation.lies_stopped``) waiting gains nothing, and the ordinary speed term holds -- the
boat sails round a ship stopped in her way (a single course over the horizon scores a
detour as sailing away) instead of waiting for her for ever.
"""

from __future__ import annotations

import numpy as np

from usv_guidance.behaviours.situation import Situation

class Waypoint:
    name = "waypoint"
    W_COURSE = 1.0
    W_SPEED = 2.0

    @staticmethod
    def distance_left_from_m(s: Situation) -> float | None:
        """The distance to the waypoint now, d0, when the speed term measures the distance left at
        the horizon's end instead (within the horizon's reach of it, some nearby vessel under way);
        else None."""
        if s.goal_m is None:
            return None
        d0 = float(np.hypot(s.goal_m[0] - s.own.east_m, s.goal_m[1] - s.own.north_m))
        if 0.0 < d0 < s.cruise_mps * s.pred.horizon_s and (not s.targets or not s.lies_stopped().all()):
            return d0
        return None

    def cost(self, s: Situation) -> np.ndarray:
        course = s.off_nominal_deg / 90.0
        speed = 1.0 - s.cand.speed_factors
        d0 = self.distance_left_from_m(s)
        if d0 is not None:
            speed = np.hypot(s.goal_m[0] - s.pred.east_m[:, -1], s.goal_m[1] - s.pred.north_m[:, -1]) / d0
        return self.W_COURSE * course + self.W_SPEED * speed
