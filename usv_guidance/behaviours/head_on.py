"""Rule 14: meeting on reciprocal or nearly reciprocal courses, each alters to starboard so
that they pass port to port.

While the closest approach is still ahead: no course to port of the one held when the
meeting began (``give_way.not_to_port``, ``GiveWay.W_PORT``), no small alteration (Rule 8),
and passing with the other vessel on the own starboard hand costs ``W_STARBOARD_PASS`` x
closeness. Latched past the closest approach as Rule 15 is.
"""

from __future__ import annotations

import numpy as np

from usv_guidance.behaviours.give_way import GiveWay, apparent, not_to_port
from usv_guidance.behaviours.rule import Rule
from usv_guidance.behaviours.situation import Situation
from usv_guidance.colregs import EncounterType
from usv_guidance.encounters import Encounter


class HeadOn(Rule):
    name = "rule 14"
    governs = (EncounterType.HEAD_ON,)
    W_STARBOARD_PASS = 20.0

    def latched(self, enc: Encounter) -> bool:
        return enc.past_cpa

    def cost(self, s: Situation, enc: Encounter, index: int) -> np.ndarray:
        return (not_to_port(s, enc, GiveWay.W_PORT) + apparent(s, enc)
                + self.W_STARBOARD_PASS * s.target_to_starboard_at_cpa(index) * s.closeness(index))
