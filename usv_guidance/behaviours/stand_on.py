"""Rule 17: the stand-on vessel (crossing with the other on her port side, or being overtaken).

* (a)(i) keep course and speed: any course more than ``situation.KEEP_COURSE_DEG`` off the one held
  when the encounter began, or any other speed, costs ``W_KEEP`` -- more than any risk the
  give-way vessel is expected to remove (that risk is not counted: ``safety``). Not while
  the own ship is keeping out of the way of a third vessel (``Situation.giving_way``): one
  course cannot be kept for one ship and changed for another, and the give-way duty comes
  first; the own ship then acts as under (a)(ii). Nor once that course has passed abeam of
  her waypoint: she has arrived, and slows and turns for it (``Situation.bound_to_keep``).
* (a)(ii) once the give-way vessel is plainly not acting, the own ship may act, but not by
  a course to port for a vessel on her own port side (Rule 17(c)): ``W_PORT``. The side is
  the one she bore on when the meeting began (``Situation.on_port_side_at_start``).
* (b) once collision cannot be avoided by the give-way vessel alone, the own ship must act
  as best aids avoidance: the port turn is still discouraged, lightly (``W_PORT_MUST``).
"""

from __future__ import annotations

import numpy as np

from usv_guidance.behaviours.give_way import not_to_port
from usv_guidance.behaviours.rule import Rule
from usv_guidance.behaviours.situation import Situation
from usv_guidance.colregs import Action, EncounterType
from usv_guidance.encounters import Encounter


class StandOn(Rule):
    name = "rule 17"
    governs = (EncounterType.CROSSING_STAND_ON, EncounterType.OVERTAKEN)
    W_KEEP = 60.0
    W_PORT = 30.0
    W_PORT_MUST = 6.0

    def latched(self, enc: Encounter) -> bool:
        """Acting for a vessel on her port side (Rule 17(c)), the no-port-turn holds past the
        closest approach too: a turn back to port for her waypoint would close the other again."""
        return enc.past_cpa and acting_for_port_side(enc)

    def cost(self, s: Situation, enc: Encounter, index: int) -> np.ndarray:
        if s.bound_to_keep(enc):
            return self.W_KEEP * ~s.keeps(enc)
        if enc.action is Action.KEEP and s.past_goal(enc.ref_heading_deg):
            return np.zeros(len(s.cand.headings_deg))    # arrived: no course left to keep
        if not s.on_port_side_at_start(enc):
            return np.zeros(len(s.cand.headings_deg))
        weight = self.W_PORT if enc.action is Action.RULE17_MAY else self.W_PORT_MUST
        return not_to_port(s, enc, weight)


def acting_for_port_side(enc: Encounter) -> bool:
    """A stand-on vessel that Rule 17(a)(ii) or (b) lets act, for a vessel that bore on her port
    side when the meeting began: Rule 17(c) forbids her a turn to port."""
    return (enc.stand_on and enc.action in (Action.RULE17_MAY, Action.RULE17_MUST)
            and Situation.on_port_side_at_start(enc))
