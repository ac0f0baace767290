"""The way back: what a manoeuvre leaves to do after the horizon.

Each candidate is one course and speed held over the horizon, and the waypoint behaviour
scores how far it strays from the way to the goal while it is flown. What it leaves behind
is scored by nobody: a stand-on vessel freed by Rule 17 that turns away just enough for the
closest approach to clear m can end up running alongside the other on a near-parallel
course, the goal beyond the other's track. Each step the same choice looks best, the way
back across her bows stays shut, and the meeting never ends. A seaman slows and lets her
draw ahead, then goes back astern (``tests/test_seamanship.py`` pins the passages).

So each candidate is followed further, not flown: from its predicted end she holds on for a
wait of ``WAITS`` x the horizon (0 to 2), then turns for the waypoint at the hull's turn rate,
speeding up to cruise at its acceleration (sampled over one horizon, ``RESUME_SAMPLES``).
The wait is the first one after which every open meeting passes the encounter book's own
test for ending: the turn back keeps the other -- sailing straight on -- beyond
``SafetyMargins.clear_cpa`` x m. Where the way back is a port turn that a meeting forbids (Rules
14 and 15 until the other is past; Rule 17(c) for a stand-on vessel acting for a vessel on
her port side), that meeting must also have ended first: passed, the range opened beyond
``SafetyMargins.clear_range`` x m, and for Rules 14 and 15 the other abaft the beam.

It costs as much as lying stopped for that long would cost the waypoint behaviour:
``W_SPEED * wait / horizon`` (``Waypoint.W_SPEED``; a wait of the whole horizon costs as much
as a stop over it), and a way back that no wait up to ``WAITS[-1]`` horizons opens costs
that much.

Where it does not apply:
* a candidate whose end lies at the waypoint has nothing left to do, and samples after she
  is there do not count (what passes over a waypoint she has reached is not her way);
* within the horizon's reach of the waypoint (cruise speed x horizon) the horizon itself
  sees the rest -- except the way round a vessel lying stopped: waiting for her opens
  nothing (a stop would cost less than going round, and she would wait for ever);
* a stand-on vessel bound to keep her course and speed (Rule 17(a)(i)) is not charged for
  keeping them, as in the collision-risk term;
* a vessel lying stopped is passed like a rock, on whichever side is best: no side to keep.

It is worked out only for the candidates that can still win (``WayBack.cost_for``): the
``FIRST`` cheapest by the other terms, then those no dearer than the best of them.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from usv_guidance.behaviours.situation import PORT_TOLERANCE_DEG, Situation
from usv_guidance.behaviours.stand_on import acting_for_port_side
from usv_guidance.behaviours.waypoint import Waypoint
from usv_guidance.encounters import RESUME_SAMPLES
from usv_guidance.kernels import way_back_inputs as way_back_inputs_packed
from usv_guidance.kernels import _f
from usv_guidance.kernels.numeric import _stable_argsort
from usv_guidance.kernels.tracks import way_back_waits as _waits
from usv_guidance.traffic import Traffic
from usv_guidance.margins import MARGINS

WAITS = (0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0)   # in horizons
WAITS_ARRAY = np.asarray(WAITS)
FIRST = 6          # candidates whose way back is worked out before the rest are bounded


def meetings(s: Situation) -> list:
    """The meetings the way back waits for, as (encounter, target index): every open one; within
    the horizon's reach of the waypoint (cruise speed x horizon) only those with a vessel lying
    stopped -- the horizon itself sees the rest. None without a waypoint or the hull's limits."""
    if s.goal_m is None or s.limits is None or not s.encounters:
        return []
    near = math.hypot(s.goal_m[0] - s.own.east_m, s.goal_m[1] - s.own.north_m) < s.cruise_mps * s.pred.horizon_s
    stopped = s.lies_stopped()
    return [(enc, i) for enc, _, i in s.encounters if stopped[i] or not near]


def meeting_flags(enc) -> tuple[bool, bool]:
    """(beam, no_port) of a meeting: a head-on or crossing give-way meeting ends only with the
    other abaft the beam (Rules 14 and 15); the meetings that forbid a port turn while they last
    are those, until the other is past, and a stand-on vessel acting for a vessel on her port
    side (Rule 17(c))."""
    sided = enc.type.sided
    return sided, sided or acting_for_port_side(enc)


def way_back_inputs(s: Situation, meetings, limits) -> tuple:
    """The kernel's inputs for ``meetings`` ((encounter, target index) pairs), once per decision:
    their target indices, abaft-the-beam and no-port-turn flags (``meeting_flags``) and courses
    at their start, the candidates and their prediction, the traffic, the waits and the
    thresholds of the encounter book's test for ending: the closest approach has passed, the
    range exceeds ``SafetyMargins.clear_range`` x m, a head-on or crossing give-way vessel has the
    other abaft her beam, and turning for the waypoint at the hull's rate, speeding up to
    cruise at its acceleration (``RESUME_SAMPLES`` over one horizon), keeps the other beyond
    ``SafetyMargins.clear_cpa`` x m."""
    # (neither flag holds for a vessel lying stopped: she is passed like a rock, on whichever
    # side is best; the kernel drops them for her)
    flags = [meeting_flags(enc) for enc, _ in meetings]
    traffic = Traffic.of(s.targets)
    m = s.safe_distance_m
    return way_back_inputs_packed(
        (np.array([i for _, i in meetings], dtype=np.intp), np.array([f[0] for f in flags], dtype=bool),
         np.array([f[1] for f in flags], dtype=bool), np.array([enc.ref_heading_deg for enc, _ in meetings], dtype=float)),
        (s.cand.headings_deg, s.cand.speeds_mps, s.pred.east_m, s.pred.north_m, s.pred.tcpa_s),
        (traffic.east_m, traffic.north_m, traffic.cog_deg, traffic.sog_mps, traffic.radius_m, s.lies_stopped()),
        WAITS_ARRAY, s.goal_m,
        (s.pred.horizon_s, m, s.cruise_mps, limits.max_turn_rate_deg_s, limits.max_accel_mps2, PORT_TOLERANCE_DEG,
         MARGINS.clear_range * m, MARGINS.clear_cpa * m, RESUME_SAMPLES))


class WayBack:
    name = "way back"
    W_SPEED = Waypoint.W_SPEED   # a wait of the whole horizon costs as much as a stop over it

    @staticmethod
    def meetings(s: Situation):
        """What one decision's way back waits for: the meetings (``meetings``), their arrays
        for the kernel, and the candidates that keep the course and speed of each stand-on
        meeting still bound to keep them (not charged, as in the collision-risk term); None
        with no meeting to wait for. Within the horizon's reach of the waypoint the horizon
        sees the rest -- but not the way round a vessel lying stopped on it: waiting for her
        opens nothing."""
        met = meetings(s)
        if not met:
            return None
        keeping = [s.keeps(enc) for enc, _ in met if s.bound_to_keep(enc)]
        return met, way_back_inputs(s, met, s.limits), keeping

    def cost_for(self, s: Situation, so_far: np.ndarray) -> np.ndarray:
        """[C] the way back's cost for the candidates that can still win, 0 for the others: the
        way back only adds, so it is worked out for the ``FIRST`` cheapest by the other terms
        (``so_far``, in ``argsort(kind="stable")``'s order: the order decides which candidate of
        a tie is worked out), then for those no dearer than the best of them."""
        met = self.meetings(s)
        if met is None:
            return np.zeros(len(so_far))
        _, inputs, keeping = met
        keeps = np.array(keeping, dtype=bool).reshape(len(keeping), len(so_far))
        return _staged(_f(so_far), FIRST, self.W_SPEED, keeps, inputs)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _staged(so_far, first_n, w_speed, keeping, inputs):
    """``WayBack.cost_for`` in one pass: ``inputs`` as ``kernels.way_back_inputs`` packs them,
    ``keeping`` [K, C] the candidates not charged (they keep a bound stand-on meeting's course
    and speed)."""
    met, tracks, traffic, waits, scalars, k_n = inputs
    c_n = so_far.shape[0]
    order = _stable_argsort(so_far)
    n_first = min(first_n, c_n)
    back = np.zeros(c_n)
    rows = order[:n_first].copy()
    waited = _waits(rows, met, tracks, traffic, waits, scalars, k_n)
    bound = np.inf
    for q in range(n_first):
        c = rows[q]
        cost = _charge(waited[q], c, w_speed, keeping)
        back[c] = cost
        v = so_far[c] + cost
        if v != v or bound != bound:      # np.min: a NaN wins
            bound = np.nan
        elif v < bound:
            bound = v
    rest = np.empty(c_n - n_first, dtype=np.int64)
    n_rest = 0
    for q in range(n_first, c_n):
        if so_far[order[q]] <= bound:
            rest[n_rest] = order[q]
            n_rest += 1
    if n_rest:
        waited = _waits(rest[:n_rest].copy(), met, tracks, traffic, waits, scalars, k_n)
        for q in range(n_rest):
            c = rest[q]
            back[c] = back[c] + _charge(waited[q], c, w_speed, keeping)
    return back


@numba.njit(cache=True, nogil=True, inline="always")
def _charge(wait, c, w_speed, keeping):
    """W_SPEED x the wait of candidate ``c``, none where it keeps a bound stand-on meeting's
    course and speed (``keeping`` [K, C])."""
    for k in range(keeping.shape[0]):
        if keeping[k, c]:
            return 0.0
    return w_speed * wait
