"""Rule 13: the overtaking vessel keeps out of the way of the one she overtakes, on either
side. This project passes her to starboard by preference (``W_PORT``, lighter than a
crossing's) with a readily apparent alteration (Rule 8); both weigh by how close the
candidate would pass her (``Situation.closeness``: nothing from three times m out), since
either side is lawful and a course that keeps well clear of her is no overtaking manoeuvre
at all -- a vessel far ahead of the ship she overtook may turn for her goal on any side."""

from __future__ import annotations

import numpy as np

from usv_guidance.behaviours import give_way
from usv_guidance.behaviours.situation import Situation
from usv_guidance.encounters import Encounter

W_PORT = 8.0


def cost(s: Situation, enc: Encounter, index: int) -> np.ndarray:
    return (give_way.not_to_port(s, enc, W_PORT) + give_way.apparent(s, enc)) * s.closeness(index)
