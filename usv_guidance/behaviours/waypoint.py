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

import math

import numba
import numpy as np

from usv_guidance.behaviours.situation import Situation
from usv_guidance.kernels import _f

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
        d0 = self.distance_left_from_m(s)
        gx, gy = (float(s.goal_m[0]), float(s.goal_m[1])) if d0 is not None else (0.0, 0.0)
        return _cost(_f(s.off_nominal_deg), _f(s.cand.speed_factors), _f(s.pred.east_m), _f(s.pred.north_m),
                     d0 is not None, gx, gy, d0 or 1.0, (self.W_COURSE, self.W_SPEED))


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _cost(off_nominal_deg, factor, east, north, to_end, gx, gy, d0, w):
    """[C] ``Waypoint.cost``: W_COURSE x off / 90 deg + W_SPEED x (1 - speed factor), or with
    ``to_end`` x the distance left at the horizon's end (``east``/``north`` [C, K]) over ``d0``."""
    w_course, w_speed = w
    last = east.shape[1] - 1
    out = np.empty(factor.shape[0])
    for c in range(factor.shape[0]):
        if to_end:
            sp = math.hypot(gx - east[c, last], gy - north[c, last]) / d0
        else:
            sp = 1.0 - factor[c]
        out[c] = w_course * (off_nominal_deg[c] / 90.0) + w_speed * sp
    return out
