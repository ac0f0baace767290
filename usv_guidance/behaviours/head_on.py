"""Rule 14: meeting on reciprocal or nearly reciprocal courses, each alters to starboard so
that they pass port to port.

While the closest approach is still ahead: no course to port of the one held when the
meeting began (``give_way.not_to_port``, ``GiveWay.W_PORT``), no small alteration (Rule 8),
and passing with the other vessel on the own starboard hand costs ``W_STARBOARD_PASS`` x
closeness. Latched past the closest approach as Rule 15 is.
"""

from __future__ import annotations

import numba
import numpy as np

from usv_guidance.behaviours.give_way import GiveWay
from usv_guidance.behaviours.rule import Rule, meeting_arrays, on_starboard_hand, port_turn, small_alteration
from usv_guidance.behaviours.situation import PORT_TOLERANCE_DEG, Situation
from usv_guidance.kernels import _f
from usv_guidance.kernels.numeric import _closeness
from usv_guidance.colregs import EncounterType
from usv_guidance.encounters import Encounter


class HeadOn(Rule):
    name = "rule 14"
    governs = (EncounterType.HEAD_ON,)
    W_STARBOARD_PASS = 20.0

    def latched(self, enc: Encounter) -> bool:
        return enc.past_cpa

    def cost(self, s: Situation, enc: Encounter, index: int) -> np.ndarray:
        alt, factor, cpa, rel_e, rel_n, scale_m = meeting_arrays(s, enc)
        w = (GiveWay.W_PORT, PORT_TOLERANCE_DEG, GiveWay.W_SMALL, GiveWay.MIN_ALTERATION_DEG, self.W_STARBOARD_PASS)
        return _cost(alt, factor, cpa, rel_e, rel_n, int(index), _f(s.cand.headings_deg), scale_m, w)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _cost(alt, factor, cpa, rel_e, rel_n, index, head_deg, scale_m, w):
    """[C] ``HeadOn.cost``: (port turn + small alteration) + starboard pass x closeness."""
    w_port, port_tol_deg, w_small, min_alteration_deg, w_starboard = w
    out = np.empty(alt.shape[0])
    for c in range(alt.shape[0]):
        starboard = on_starboard_hand(rel_e[c, index], rel_n[c, index], head_deg[c])
        out[c] = ((port_turn(alt[c], w_port, port_tol_deg) + small_alteration(alt[c], factor[c], w_small,
                                                                               min_alteration_deg))
                  + (w_starboard * starboard) * _closeness(cpa[c, index], scale_m))
    return out
