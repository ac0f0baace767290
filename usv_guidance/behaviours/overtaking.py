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

import numpy as np

from usv_guidance.behaviours.give_way import apparent, not_to_port
from usv_guidance.behaviours.rule import Rule
from usv_guidance.behaviours.situation import Situation
from usv_guidance.colregs import EncounterType
from usv_guidance.encounters import Encounter


class Overtaking(Rule):
    name = "rule 13"
    governs = (EncounterType.OVERTAKING,)
    W_PORT = 8.0

    def cost(self, s: Situation, enc: Encounter, index: int) -> np.ndarray:
        cost = (not_to_port(s, enc, self.W_PORT) + apparent(s, enc)) * s.closeness(index)
        if s.forward_of_target_beam(index):
            cost = cost * s.ahead_of_target(index)   # astern of her: no side to keep
        return cost
