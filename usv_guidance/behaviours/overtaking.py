"""Rule 13: the overtaking vessel keeps out of the way of the one she overtakes, on either
side. This project passes her to starboard by preference (``W_PORT``, lighter than a
crossing's) with a readily apparent alteration (Rule 8); both weigh by how close the
candidate would pass her (``Situation.closeness``: nothing from three times m out), since
either side is lawful and a course that keeps well clear of her is no overtaking manoeuvre
at all -- a vessel far ahead of the ship she overtook may turn for her goal on any side.

The preference holds while she is still coming up on the other. Once she is forward of the
other's beam, a course that passes astern of her is no overtaking manoeuvre either: only the
safety behaviour's closest approach binds it (until she is finally past and clear she is
still the vessel to keep out of the way, Rule 13(d)), while a course across the other's bow
keeps the full preference -- she does not cut in ahead of the ship she has just overtaken.
A side taken from the course of the meeting's start means nothing astern of her: a boat that
overtook, lay stopped at her goal and watched the other come up would otherwise rather stay
stopped than take the course to port, astern of her, back to the goal."""

from __future__ import annotations

import math

import numba
import numpy as np

from usv_guidance.behaviours.give_way import GiveWay
from usv_guidance.behaviours.rule import Rule, ahead_of_bow, meeting_arrays, port_turn, small_alteration
from usv_guidance.behaviours.situation import PORT_TOLERANCE_DEG, Situation
from usv_guidance.colregs import EncounterType
from usv_guidance.encounters import Encounter
from usv_guidance.kernels.numeric import _closeness
from usv_guidance.traffic import Traffic


class Overtaking(Rule):
    name = "rule 13"
    governs = (EncounterType.OVERTAKING,)
    W_PORT = 8.0

    def cost(self, s: Situation, enc: Encounter, index: int) -> np.ndarray:
        alt, factor, cpa, rel_e, rel_n, scale_m = meeting_arrays(s, enc)
        w = (self.W_PORT, PORT_TOLERANCE_DEG, GiveWay.W_SMALL, GiveWay.MIN_ALTERATION_DEG)
        return _cost(alt, factor, cpa, rel_e, rel_n, int(index), float(Traffic.of(s.targets).cog_deg[index]),
                     scale_m, w, s.forward_of_target_beam(index))


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _cost(alt, factor, cpa, rel_e, rel_n, index, cog_deg, scale_m, w, forward):
    """[C] ``Overtaking.cost``: (port turn + small alteration) x closeness; forward of her beam,
    x ahead of her bow (astern of her no side to keep)."""
    w_port, port_tol_deg, w_small, min_alteration_deg = w
    rad = math.radians(cog_deg)
    sin_t, cos_t = math.sin(rad), math.cos(rad)
    out = np.empty(alt.shape[0])
    for c in range(alt.shape[0]):
        v = (port_turn(alt[c], w_port, port_tol_deg) + small_alteration(alt[c], factor[c], w_small,
                                                                         min_alteration_deg)) * _closeness(cpa[c, index], scale_m)
        if forward:
            v = v * ahead_of_bow(rel_e[c, index], rel_n[c, index], sin_t, cos_t)
        out[c] = v
    return out
