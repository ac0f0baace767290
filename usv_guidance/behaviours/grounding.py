"""Grounding: keep off the rocks and on the chart.

A candidate whose predicted path touches a rock or leaves the chart before the
  closest approaches have passed costs ``W_GROUND * (1 + 1 - t_hit / horizon)``. The
  global behaviour's own course is exempt: it is no straight line but a descent of Eq. (13)
  around the rocks (or the escape from a trap), whose every step the planner proves free.
"""

from __future__ import annotations

import numpy as np

from usv_guidance.behaviours.situation import Situation


class Grounding:
    name = "grounding"
    W_GROUND = 200.0

    def cost(self, s: Situation) -> np.ndarray:
        t_hit = s.pred.t_ground_s
        if not np.isfinite(t_hit).any():      # no candidate's path touches a rock within the horizon
            return np.zeros(len(t_hit))
        cost = np.where(np.isfinite(t_hit), self.W_GROUND * (2.0 - np.minimum(t_hit, s.pred.horizon_s) / s.pred.horizon_s),
                        0.0)
        return np.where(s.follows_waypoint(), 0.0, cost)
