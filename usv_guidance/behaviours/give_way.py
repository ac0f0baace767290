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

import numpy as np

from usv_guidance.behaviours.rule import Rule
from usv_guidance.behaviours.situation import PORT_TOLERANCE_DEG, Situation
from usv_guidance.colregs import EncounterType
from usv_guidance.encounters import Encounter


def not_to_port(s: Situation, enc: Encounter, weight: float) -> np.ndarray:
    """``weight`` for each candidate more than ``PORT_TOLERANCE_DEG`` to port of the meeting's start."""
    return weight * (s.alteration_deg(enc) < -PORT_TOLERANCE_DEG)


def apparent(s: Situation, enc: Encounter) -> np.ndarray:
    """``GiveWay.W_SMALL`` for a starboard alteration too small to be readily apparent (Rule 8)."""
    alt = s.alteration_deg(enc)
    return GiveWay.W_SMALL * ((alt > 1.0) & (alt < GiveWay.MIN_ALTERATION_DEG) & (s.cand.speed_factors >= 1.0))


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
        return (not_to_port(s, enc, self.W_PORT) + self.W_AHEAD * s.ahead_of_target(index) * s.closeness(index)
                + apparent(s, enc))
