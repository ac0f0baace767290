"""Rule 14: meeting on reciprocal or nearly reciprocal courses, each alters to starboard so
that they pass port to port.

While the closest approach is still ahead: no course to port of the one held when the
meeting began (``give_way.not_to_port``), no small alteration (Rule 8), and passing with
the other vessel on the own starboard hand costs ``W_STARBOARD_PASS`` x closeness.
"""

from __future__ import annotations

import numpy as np

from usv_guidance.behaviours import give_way
from usv_guidance.behaviours.situation import Situation
from usv_guidance.encounters import Encounter

W_STARBOARD_PASS = 20.0


def cost(s: Situation, enc: Encounter, index: int) -> np.ndarray:
    return (give_way.not_to_port(s, enc) + give_way.apparent(s, enc)
            + W_STARBOARD_PASS * s.target_to_starboard_at_cpa(index) * s.closeness(index))
