"""Grounding: keep off the rocks and on the chart.

A candidate whose predicted path touches a rock or leaves the chart before the
  closest approaches have passed costs ``W_GROUND * (1 + 1 - t_hit / horizon)``. The
  global behaviour's own course is exempt: it is no straight line but a descent of Eq. (13)
  around the rocks (or the escape from a trap), whose every step the planner proves free.
"""

from __future__ import annotations

import numba
import numpy as np

from usv_guidance.behaviours.situation import Situation
from usv_guidance.kernels import _f
from usv_guidance.kernels.numeric import _minimum


class Grounding:
    name = "grounding"
    W_GROUND = 200.0

    def cost(self, s: Situation) -> np.ndarray:
        t_hit = s.pred.t_ground_s
        if not np.isfinite(t_hit).any():      # no candidate's path touches a rock within the horizon
            return np.zeros(len(t_hit))
        return _cost(_f(t_hit), _f(s.off_nominal_deg), _f(s.cand.speed_factors), float(s.pred.horizon_s),
                     self.W_GROUND)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _cost(t_hit_s, off_nominal_deg, factor, horizon_s, w_ground):
    """[C] ``Grounding.cost``: W_GROUND x (2 - min(t_hit, horizon) / horizon) for a path that
    touches a rock or leaves the chart within the horizon, 0 for the global behaviour's own
    course at full speed (within 0.5 deg of it, the speed factor 1)."""
    out = np.zeros(t_hit_s.shape[0])
    for c in range(t_hit_s.shape[0]):
        t = t_hit_s[c]
        if abs(t) < np.inf and not (off_nominal_deg[c] < 0.5 and factor[c] >= 1.0):
            out[c] = w_ground * (2.0 - _minimum(t, horizon_s) / horizon_s)
    return out
