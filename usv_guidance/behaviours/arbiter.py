"""The helm: one decision against all targets, from the behaviours' objective functions.

Every behaviour scores every candidate manoeuvre (a course and a speed, ``prediction``);
the arbiter adds the scores and takes the cheapest candidate -- the least-bad lawful
manoeuvre when the rules pull different ways. The terms, each documented in its module:

=====================  =========================================================
``collision risk``     ``collision_risk``: the closest approach to every nearby target >= m
``grounding``          ``grounding``: the path stays off the rocks and on the chart
``rule 13/14/15/17``   ``overtaking``, ``head_on``, ``give_way``, ``stand_on``: one
                       per open encounter whose closest approach is still ahead
``rule 8``             ``steadiness``: hold a decision, no series of small changes
``waypoint``           ``waypoint``: stay near what the global mode would steer
``way back``           ``way_back``: after the horizon, the way to the waypoint opens soon
=====================  =========================================================

Once the closest approach of a head-on or crossing give-way meeting has passed (latched:
it does not return when a turn brings the range down again), Rules 14/15 still score the
candidates that would close the range again, until the meeting ends -- she does not come
back to port across the passing. The same holds for a stand-on vessel acting for a vessel
on her port side (Rule 17(c)). Other meetings' rule terms end at the closest approach.

Rule terms are not applied to a vessel lying stopped (``situation.NOT_UNDER_WAY_FRACTION``):
she is kept clear of like a rock, and passed on whichever side is best.

While Rule 17(b) holds for one vessel (the own ship alone must avoid her, now), the side
rules of meetings whose closest approach comes later are suspended: the own ship takes
"such action as will best aid to avoid collision" with the vessel at hand, and the
immediate danger comes first (Rule 2(b)). Those later vessels are still kept clear of by
the safety behaviour, and their rules return once the danger has passed.

The decision carries why: the term that most separates it from simply following the
waypoint, the encounter it serves, and the predicted closest approach.

Each term is one behaviour object (``collision_risk``, ``grounding``, ``steadiness``,
``waypoint``, ``way_back``, and one ``rule.Rule`` per COLREGS rule); the arbiter asks the
active ones for their objectives and adds them, and knows none of their arithmetic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba
import numpy as np

from usv_guidance.behaviours.collision_risk import CollisionRisk
from usv_guidance.behaviours.give_way import GiveWay
from usv_guidance.behaviours.grounding import Grounding
from usv_guidance.behaviours.head_on import HeadOn
from usv_guidance.behaviours.overtaking import Overtaking
from usv_guidance.behaviours.rule import Rule
from usv_guidance.behaviours.situation import Situation
from usv_guidance.behaviours.stand_on import StandOn
from usv_guidance.behaviours.steadiness import Steadiness
from usv_guidance.behaviours.way_back import WayBack
from usv_guidance.behaviours.waypoint import Waypoint
from usv_guidance.colregs import Action
from usv_guidance.kernels import _f
from usv_guidance.kernels.numeric import _argmin, _stable_argsort

RUNNERS_UP = 6                  # candidates offered to the helm when the chosen one cannot be flown

# the terms every decision has, in the order they are added (their sum's order is part of the decision)
ALWAYS = (CollisionRisk(), Grounding(), Steadiness(), Waypoint())
WAY_BACK = WayBack()
RULES: tuple[Rule, ...] = (HeadOn(), Overtaking(), GiveWay(), StandOn())
RULE_OF = {kind: rule for rule in RULES for kind in rule.governs}


@dataclass(frozen=True)
class Decision:
    heading_deg: float
    speed_mps: float
    speed_factor: float
    rule: str                # the term that made the difference ("waypoint" when none did)
    target_id: str           # the vessel it is about ("" when none)
    cpa_m: float             # predicted closest approach to the nearest target, with this decision
    cpa_target_id: str
    terms: dict              # name -> cost of the chosen candidate
    runners_up: tuple = ()   # (heading_deg, speed_mps, speed_factor, cpa_m) of the next cheapest candidates
    # every candidate, for whoever shows the decision (``view``): their headings, speeds and total
    # costs [C], and each term over them (the arrays ``terms_of`` made; nothing is computed for it)
    candidates: tuple = ()   # (headings_deg [C], speeds_mps [C], total [C])
    term_costs: dict = field(default_factory=dict)


def ruled(s: Situation):
    """The open encounters whose COLREGS rule scores the candidates now, in order, each as
    (encounter, its rule, target index, latched): latched past the closest approach, the rule
    counts only on the candidates that would close the range again (``Rule.latched``)."""
    emergency = min((geo.tcpa_s for enc, geo, _ in s.encounters
                     if enc.action is Action.RULE17_MUST and geo.tcpa_s > 0), default=math.inf)
    stopped = s.lies_stopped()
    for enc, geo, i in s.encounters:
        rule = RULE_OF[enc.type]
        latched = rule.latched(enc)
        if not latched and geo.tcpa_s <= 0:   # the closest approach has passed: safety alone keeps her clear
            continue
        if geo.tcpa_s > emergency:   # Rule 2(b): the vessel that must be avoided now comes first
            continue
        if stopped[i]:
            continue          # she lies stopped: an obstacle to keep clear of, no side to keep
        yield enc, rule, i, latched


def behaviour_terms(s: Situation) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Every behaviour's objective over the candidates but the way back, by name (rules per
    encounter), and their sum in the dict's order."""
    terms = {b.name: b.cost(s) for b in ALWAYS}
    for enc, rule, i, latched in ruled(s):
        ahead = None
        if latched:
            ahead = s.pred.tcpa_s[:, i] > 0
            if not ahead.any():
                continue
        key = f"{rule.name}:{enc.other}"
        c = rule.cost(s, enc, i)
        terms[key] = terms.get(key, 0.0) + (c if ahead is None else c * ahead)
    return terms, sum(terms.values())


def terms_of(s: Situation) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Every behaviour's objective over the candidates, by name (rules per encounter), and their
    sum: ``sum(terms.values())`` in the dict's order (the way back, added last, onto the sum of
    the others, which bounded it)."""
    terms, so_far = behaviour_terms(s)
    back = WAY_BACK.cost_for(s, so_far)
    terms[WAY_BACK.name] = back
    return terms, so_far + back


@numba.njit(cache=True, nogil=True)
def _picks(total, off_nominal_deg, factor, cpa, runners_up):
    """The cheapest candidate (``total`` [C]), the reference (the waypoint's course at cruise
    speed: least ``off_nominal_deg`` + 1000 x (1 - speed ``factor``)), the target nearest to the
    cheapest (``cpa`` [C, N]; -1: none), how many runners-up, then the runners-up (the next
    cheapest in ``argsort(kind="stable")``'s order, at most ``runners_up``)."""
    c_n = total.shape[0]
    best = _argmin(total)
    nominal = np.empty(c_n)
    for c in range(c_n):
        nominal[c] = off_nominal_deg[c] + 1000.0 * (1.0 - factor[c])
    picks = np.full(4 + runners_up, -1, dtype=np.int64)
    picks[0] = best
    picks[1] = _argmin(nominal)
    if cpa.shape[1]:
        picks[2] = _argmin(cpa[best])
    order = _stable_argsort(total)
    k = 0
    for q in range(1, min(1 + runners_up, c_n)):
        if order[q] != best:
            picks[4 + k] = order[q]
            k += 1
    picks[3] = k
    return picks


def decide(s: Situation) -> Decision:
    terms, total = terms_of(s)
    cpa = s.pred.cpa_m if s.targets else np.zeros((len(total), 0))
    best, ref, j, n_next, *next_ = _picks(_f(total), _f(s.off_nominal_deg), _f(s.cand.speed_factors), _f(cpa),
                                          RUNNERS_UP).tolist()
    next_ = next_[:n_next]
    rule, target = "waypoint", ""
    if best != ref:   # the reference: follow the waypoint at cruise speed
        gains = {k: float(v[ref] - v[best]) for k, v in terms.items() if k != "waypoint"}
        key = max(gains, key=gains.get)
        if gains[key] > 0:
            rule, _, target = key.partition(":")
    cpa, cpa_target = math.inf, ""
    if s.targets:
        cpa, cpa_target = float(s.pred.cpa_m[best, j]), s.targets[j].target_id
        if not target and rule == "collision risk":
            target = cpa_target
    # each runner-up's nearest approach by NumPy's own min (which of -0.0 and 0.0 it keeps is its own)
    nearest = s.pred.cpa_m[next_].min(axis=1).tolist() if s.targets else [math.inf] * len(next_)
    runners_up = tuple(zip(s.cand.headings_deg[next_].tolist(), s.cand.speeds_mps[next_].tolist(),
                           s.cand.speed_factors[next_].tolist(), nearest))
    return Decision(float(s.cand.headings_deg[best]), float(s.cand.speeds_mps[best]),
                    float(s.cand.speed_factors[best]), rule, target, cpa, cpa_target,
                    {k: float(v[best]) for k, v in terms.items()}, runners_up,
                    (s.cand.headings_deg, s.cand.speeds_mps, total), terms)
