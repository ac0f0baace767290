"""The waypoint behaviour: the global (LSDA-APF descent) mode's wish, as an objective.

Without traffic the vessel steers what the potential field descends to (``nominal``) at its
cruise speed. Among manoeuvres, the one closer to that wins:
``W_COURSE * |course - nominal| / 90 deg + W_SPEED * (1 - speed factor)``: a 90 deg
deviation costs as much as half a stop -- a seaman alters course before he stops.
"""

from __future__ import annotations

import numpy as np

from usv_guidance.behaviours.situation import Situation
from usv_guidance.geometry import wrap_deg_180

W_COURSE = 1.0
W_SPEED = 2.0


def deviation(s: Situation) -> np.ndarray:
    course = np.abs(wrap_deg_180(s.cand.headings_deg - s.nominal_heading_deg)) / 90.0
    return W_COURSE * course + W_SPEED * (1.0 - s.cand.speed_factors)
