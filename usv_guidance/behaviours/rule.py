"""What a COLREGS rule is to the arbiter: one object per rule, for the meetings it governs.

A rule says which meetings it governs (``governs``: encounter types), whether it still
holds for a meeting whose closest approach has passed (``latched``), and what each
candidate manoeuvre costs under it (``cost``, [C]). Its weights are class attributes,
named; angles carry ``_DEG``. The arbiter (``arbiter``) asks each open meeting's rule for
its cost and adds them; it knows no rule's arithmetic.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numba
import numpy as np

from usv_guidance.behaviours.situation import Situation
from usv_guidance.colregs import EncounterType
from usv_guidance.encounters import Encounter
from usv_guidance.kernels import _f
from usv_guidance.margins import MARGINS



class Rule:
    name: ClassVar[str]                            # the term's name: "rule 14"
    governs: ClassVar[tuple[EncounterType, ...]]   # the meetings it is the rule of

    def latched(self, enc: Encounter) -> bool:
        """Past the closest approach, the rule still scores the candidates that would close the
        range again (Rule 8(d): "until the other vessel is finally past and clear"). None by
        default: the safety behaviour alone keeps her clear after it."""
        return False

    def cost(self, s: Situation, enc: Encounter, index: int) -> np.ndarray:
        raise NotImplementedError



# The per-candidate facts the side rules weigh, one value at a time (each rule's kernel adds
# them in its own order). ``a``: the candidate's course off the meeting's start (+ starboard).

@numba.njit(cache=True, nogil=True, inline="always")
def port_turn(a, w_port, port_tol_deg):
    """``w_port`` for a course more than ``port_tol_deg`` to port of the meeting's start."""
    return w_port * (1.0 if a < -port_tol_deg else 0.0)


@numba.njit(cache=True, nogil=True, inline="always")
def small_alteration(a, speed_factor, w_small, min_alteration_deg):
    """``w_small`` for a starboard alteration under ``min_alteration_deg`` with the speed kept:
    not readily apparent (Rule 8)."""
    return w_small * (1.0 if a > 1.0 and a < min_alteration_deg and speed_factor >= 1.0 else 0.0)


@numba.njit(cache=True, nogil=True, inline="always")
def ahead_of_bow(rel_e, rel_n, sin_cog, cos_cog):
    """1 where the own ship passes ahead of the other's bow (``rel``: own minus other at the
    closest approach, along her course over ground), else 0."""
    return 1.0 if rel_e * sin_cog + rel_n * cos_cog > 0 else 0.0


@numba.njit(cache=True, nogil=True, inline="always")
def on_starboard_hand(rel_e, rel_n, head_deg):
    """1 where the other lies on the own starboard hand at the closest approach, else 0."""
    rad = math.radians(head_deg)
    ex, ny = -rel_e, -rel_n        # other minus own, crossed with the own heading
    return 1.0 if (ex * math.cos(rad) - ny * math.sin(rad)) > 0 else 0.0


def meeting_arrays(s: Situation, enc: Encounter) -> tuple:
    """What a side rule's kernel reads of one meeting: each candidate's course off the meeting's
    start [C], speed factor [C], and the prediction's closest approach and own-minus-other
    offsets there [C, N]; and the closeness scale (``SafetyMargins.closeness`` x m)."""
    p = s.pred
    return (_f(s.alteration_deg(enc)), _f(s.cand.speed_factors), _f(p.cpa_m), _f(p.rel_east_at_cpa_m),
            _f(p.rel_north_at_cpa_m), MARGINS.closeness * s.safe_distance_m)
