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

import numba
import numpy as np

from usv_guidance.behaviours.situation import Situation
from usv_guidance.kernels import _f
from usv_guidance.kernels.numeric import _wrap180


class Steadiness:
    name = "rule 8"
    W_CHANGE = 0.5
    W_SMALL = 3.0
    APPARENT_DEG = 30.0

    def cost(self, s: Situation) -> np.ndarray:
        if s.previous is None:
            return np.zeros(len(s.cand.headings_deg))
        last_course, last_factor = s.previous
        return _cost(_f(s.cand.headings_deg), _f(s.cand.speed_factors), float(last_course), float(last_factor),
                     (self.W_CHANGE, self.W_SMALL, self.APPARENT_DEG))


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _cost(head_deg, factor, last_course_deg, last_factor, w):
    """[C] ``Steadiness.cost``: W_CHANGE x (turn / 90 deg + change of speed factor), and W_SMALL
    more for a turn between 1 deg and APPARENT_DEG with the speed kept or raised."""
    w_change, w_small, apparent_deg = w
    out = np.empty(head_deg.shape[0])
    for c in range(head_deg.shape[0]):
        turn = abs(_wrap180(head_deg[c] - last_course_deg))
        small = 1.0 if turn > 1.0 and turn < apparent_deg and factor[c] >= last_factor else 0.0
        out[c] = w_change * (turn / 90.0 + abs(factor[c] - last_factor)) + w_small * small
    return out
