"""What a COLREGS rule is to the arbiter: one object per rule, for the meetings it governs.

A rule says which meetings it governs (``governs``: encounter types), whether it still
holds for a meeting whose closest approach has passed (``latched``), and what each
candidate manoeuvre costs under it (``cost``, [C]). Its weights are class attributes,
named; angles carry ``_DEG``. The arbiter (``arbiter``) asks each open meeting's rule for
its cost and adds them; it knows no rule's arithmetic.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from usv_guidance.behaviours.situation import Situation
from usv_guidance.colregs import EncounterType
from usv_guidance.encounters import Encounter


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
