"""Rule 8(b): an alteration is large enough to be readily apparent and "a succession of small
alterations of course and/or speed should be avoided". Holding a decision is cheaper than
changing it: ``W_CHANGE * (|course - last course| / 90 deg + |speed factor - last factor|)``,
and a course change that is not readily apparent (under ``APPARENT_DEG`` from the last course
while some encounter is open and the speed is kept) costs ``W_SMALL`` more. ``W_CHANGE`` is
kept below the waypoint behaviour's ``W_COURSE``: a held decision resists small gains, but
never outweighs a growing deviation from the way to the goal (a vessel must not sail on
past her goal because turning back is a change).
"""

from __future__ import annotations

import numpy as np

from usv_guidance.behaviours.situation import Situation
from usv_guidance.geometry import wrap_deg_180


class Steadiness:
    name = "rule 8"
    W_CHANGE = 0.5
    W_SMALL = 3.0
    APPARENT_DEG = 30.0

    def cost(self, s: Situation) -> np.ndarray:
        if s.previous is None:
            return np.zeros(len(s.cand.headings_deg))
        last_course, last_factor = s.previous
        turn = np.abs(wrap_deg_180(s.cand.headings_deg - last_course))
        small = (turn > 1.0) & (turn < self.APPARENT_DEG) & (s.cand.speed_factors >= last_factor)
        return self.W_CHANGE * (turn / 90.0 + np.abs(s.cand.speed_factors - last_factor)) + self.W_SMALL * small
