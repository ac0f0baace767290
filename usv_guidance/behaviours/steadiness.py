"""Rule 8(b): an alteration is large enough to be readily apparent and "a succession of small
alterations of course and/or speed should be avoided". Holding a decision is cheaper than
changing it: ``W_CHANGE * (|course - last course| / 90 deg + |speed factor - last factor|)``,
and a course change that is not readily apparent (under ``APPARENT_DEG`` from the last course
while some encounter is open and the speed is kept) costs ``W_SMALL`` more. ``W_CHANGE`` is
kept below the waypoint behaviour's ``W_COURSE``: a held decision resists small gains, but
never outweighs a growing deviation from the way to the goal (a vessel must not sail on
past her goal because turning back is a change).

An alteration is held (Rule 8(b) and (d); issue 29: "a reversal within one manoeuvre time
needs a changed situation"). A command that changes the course by ``MIN_TURN_DEG`` or more
(the evaluation's least turn) is an alteration (``Alteration``, recorded by the planner). For
one manoeuvre time after it (``Timing.manoeuvre_s``: what a substantial alteration takes to
open the closest approach from nothing to m), any candidate that turns back the other way by
``MIN_TURN_DEG`` or more, from the last command or from the hull's heading now, costs
``W_HOLD``. A turn the hull is still making is held too, and so is one cut short: steadying
short of the course just commanded undoes it. The hull would finish neither turn, and the
other vessel would see neither (issue 29's 60 -> 30 -> 60-90 deg within 6 s; ship trafficgen
situation 52, 45 -> 15 -> 45 deg every 10 s for 20 minutes, as the way back of the 15 deg
course flipped between no wait and most of a horizon with the hull's own heading).

It is a preference above the others, not a duty: it outweighs the waypoint's and the way
back's terms (at most 4), Rule 8's ``W_SMALL`` and Rule 13's side (8), and is outweighed by
the rules' duties -- a port turn under Rules 14, 15 and 17(a)(ii) (30), crossing ahead (20),
Rule 17's keeping (60) -- and by the collision risk. (Rule 17(b)'s light discouragement of a
port turn, 6, is below it.) At the safety behaviour's weight (``CollisionRisk.W_UNDER`` / 2)
a stand-on vessel that had turned to port for one ship kept turning to port when a ship on
her port side came to bind her (usv trafficgen situation 48).

A changed situation frees her at once (``Alteration.holds``): a meeting began, re-opened,
ended or reached a Rule 17 stage this step, or a vessel near her turned, started, stopped or
came into reach since the alteration -- a stand-on vessel that Rule 17(b) binds must be free
to turn whichever way best aids.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numba
import numpy as np

from usv_guidance.behaviours.situation import NOT_UNDER_WAY_FRACTION, Situation
from usv_guidance.geometry import wrap_deg_180
from usv_guidance.kernels import _f
from usv_guidance.kernels.constants import MIN_TURN_DEG
from usv_guidance.kernels.numeric import _wrap180
from usv_guidance.traffic import Traffic


@dataclass(frozen=True)
class Alteration:
    """A course change of at least ``MIN_TURN_DEG`` that the planner commanded: when, to which
    side (+1 starboard, -1 port), and each vessel's course over ground then (None: lying stopped)."""

    t_s: float
    side: int
    courses_deg: dict = field(default_factory=dict)

    @staticmethod
    def of(t_s: float, last_deg: float | None, new_deg: float, traffic: Traffic, cruise_mps: float) -> "Alteration | None":
        """The alteration from the command ``last_deg`` to ``new_deg``, if it is one."""
        if last_deg is None:
            return None
        turn = float(wrap_deg_180(new_deg - last_deg))
        if abs(turn) < MIN_TURN_DEG:
            return None
        return Alteration(t_s, 1 if turn > 0 else -1, _courses(traffic, cruise_mps))

    def holds(self, t_s: float, manoeuvre_s: float, near: Traffic, events: Sequence, cruise_mps: float) -> int:
        """The side she is held to now (0: free): within one manoeuvre time of the alteration and
        nothing changed -- no encounter event this step, and every vessel ``near`` her now was
        there then, on the same course within ``MIN_TURN_DEG``, under way or stopped as then."""
        if t_s - self.t_s >= manoeuvre_s or events:
            return 0
        for tid, now in _courses(near, cruise_mps).items():
            if tid not in self.courses_deg:
                return 0
            then = self.courses_deg[tid]
            if (then is None) != (now is None):
                return 0
            if now is not None and abs(float(wrap_deg_180(now - then))) >= MIN_TURN_DEG:
                return 0
        return self.side


def _courses(traffic: Traffic, cruise_mps: float) -> dict:
    """Each vessel's course over ground, None for one lying stopped (``NOT_UNDER_WAY_FRACTION``)."""
    stopped = traffic.sog_mps < NOT_UNDER_WAY_FRACTION * cruise_mps
    return {tid: (None if stop else float(cog)) for tid, cog, stop in zip(traffic.ids, traffic.cog_deg.tolist(),
                                                                          stopped.tolist())}


class Steadiness:
    name = "rule 8"
    W_CHANGE = 0.5
    W_SMALL = 3.0
    APPARENT_DEG = 30.0
    W_HOLD = 10.0   # above every preference, below every duty (the module docstring)

    def cost(self, s: Situation) -> np.ndarray:
        if s.previous is None:
            return np.zeros(len(s.cand.headings_deg))
        last_course, last_factor = s.previous
        c = _cost(_f(s.cand.headings_deg), _f(s.cand.speed_factors), float(last_course), float(last_factor),
                  (self.W_CHANGE, self.W_SMALL, self.APPARENT_DEG))
        if s.held_side:   # the other side of the last command, or of the hull's heading now
            side = s.held_side
            back = ((wrap_deg_180(s.cand.headings_deg - float(last_course)) * side <= -MIN_TURN_DEG)
                    | (wrap_deg_180(s.cand.headings_deg - s.own.heading_deg) * side <= -MIN_TURN_DEG))
            c = c + self.W_HOLD * back
        return c


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _cost(head_deg, factor, last_course_deg, last_factor, w):
    """[C] ``Steadiness.cost``: W_CHANGE x (turn / 90 deg + change of speed factor), and W_SMALL
    more for a turn between 1 deg and APPARENT_DEG with the speed kept or raised."""
    w_change, w_small, apparent_deg = w
    out = np.empty(head_deg.shape[0])
    for c in range(head_deg.shape[0]):
        turn = abs(_wrap180(head_deg[c] - last_course_deg))
        small = 1.0 if turn > 1.0 and turn < apparent_deg and factor[c] >= last_factor else 0.0
        out[c] = w_change * (turn / 90.0 + abs(factor[c] - last_factor)) + w_small * small
    return out
