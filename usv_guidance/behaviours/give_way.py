"""Rules 15 and 16: a crossing vessel that has the other on her own starboard side keeps out
of the way, early and substantially, and avoids crossing ahead of her.

While the closest approach is still ahead:

* a course more than ``PORT_TOLERANCE_DEG`` to port of the course held when the encounter
  began costs ``W_PORT`` (turning to port for a vessel on the starboard side runs into her);
* passing ahead of her bow costs ``W_AHEAD`` x closeness (1 at a zero closest approach, 0
  at three times m: crossing ahead far off is no breach);
* a starboard alteration under ``MIN_ALTERATION_DEG`` with the speed kept is not readily
  apparent (Rule 8): ``W_SMALL``.

Past the closest approach the rule still holds for the candidates that would close the range
again, until the meeting ends: she does not come back to port across the passing.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from usv_guidance.behaviours.rule import Rule, ahead_of_bow, meeting_arrays, port_turn, small_alteration
from usv_guidance.behaviours.situation import PORT_TOLERANCE_DEG, Situation
from usv_guidance.colregs import EncounterType
from usv_guidance.encounters import Encounter
from usv_guidance.kernels import _f
from usv_guidance.kernels.numeric import _closeness
from usv_guidance.traffic import Traffic


def not_to_port(s: Situation, enc: Encounter, weight: float) -> np.ndarray:
    """``weight`` for each candidate more than ``PORT_TOLERANCE_DEG`` to port of the meeting's start
    (``rule.port_turn``, the side rules' own test)."""
    return _port_turns(_f(s.alteration_deg(enc)), float(weight), PORT_TOLERANCE_DEG)


@numba.njit(cache=True, nogil=True)
def _port_turns(alt, weight, port_tol_deg):
    out = np.empty(alt.shape[0])
    for c in range(alt.shape[0]):
        out[c] = port_turn(alt[c], weight, port_tol_deg)
    return out


class GiveWay(Rule):
    name = "rule 15"
    governs = (EncounterType.CROSSING_GIVE_WAY,)
    W_PORT = 30.0
    W_AHEAD = 20.0
    W_SMALL = 5.0
    MIN_ALTERATION_DEG = 30.0

    def latched(self, enc: Encounter) -> bool:
        return enc.past_cpa

    def cost(self, s: Situation, enc: Encounter, index: int) -> np.ndarray:
        alt, factor, cpa, rel_e, rel_n, scale_m = meeting_arrays(s, enc)
        w = (self.W_PORT, PORT_TOLERANCE_DEG, self.W_SMALL, self.MIN_ALTERATION_DEG, self.W_AHEAD)
        return _cost(alt, factor, cpa, rel_e, rel_n, int(index), float(Traffic.of(s.targets).cog_deg[index]),
                     scale_m, w)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _cost(alt, factor, cpa, rel_e, rel_n, index, cog_deg, scale_m, w):
    """[C] ``GiveWay.cost``: (port turn + ahead of her bow x closeness) + small alteration."""
    w_port, port_tol_deg, w_small, min_alteration_deg, w_ahead = w
    rad = math.radians(cog_deg)
    sin_t, cos_t = math.sin(rad), math.cos(rad)
    out = np.empty(alt.shape[0])
    for c in range(alt.shape[0]):
        ahead = ahead_of_bow(rel_e[c, index], rel_n[c, index], sin_t, cos_t)
        out[c] = ((port_turn(alt[c], w_port, port_tol_deg) + (w_ahead * ahead) * _closeness(cpa[c, index], scale_m))
                  + small_alteration(alt[c], factor[c], w_small, min_alteration_deg))
    return out
