"""The way back: what a manoeuvre leaves to do after the horizon.

Each candidate is one course and speed held over the horizon, and the waypoint behaviour
scores how far it strays from the way to the goal while it is flown. What it leaves behind
is scored by nobody: a stand-on vessel freed by Rule 17 that turns away just enough for the
closest approach to clear m can end up running alongside the other on a near-parallel
course, the goal beyond the other's track. Each step the same choice looks best, the way
back across her bows stays shut, and the meeting never ends (usv random-3-0065 sailed 375 m
east for a 291 m passage). A seaman slows and lets her draw ahead, then goes back astern.

So each candidate is followed further, not flown: from its predicted end she holds on for a
wait of ``WAITS`` x the horizon (0 to 2), then turns for the waypoint at the hull's turn rate,
speeding up to cruise at its acceleration (sampled over one horizon, ``RESUME_SAMPLES``).
The wait is the first one after which every open meeting passes the encounter book's own
test for ending: the turn back keeps the other -- sailing straight on -- beyond
``CLEAR_CPA_FACTOR`` x m. Where the way back is a port turn that a meeting forbids (Rules
14 and 15 until the other is past; Rule 17(c) for a stand-on vessel acting for a vessel on
her port side), that meeting must also have ended first: passed, the range opened beyond
``CLEAR_RANGE_FACTOR`` x m, and for Rules 14 and 15 the other abaft the beam.

It costs as much as lying stopped for that long would cost the waypoint behaviour:
``W_SPEED * wait / horizon`` (``waypoint.W_SPEED``; a wait of the whole horizon costs as much
as a stop over it), and a way back that no wait up to ``WAITS[-1]`` horizons opens costs
that much.

Where it does not apply:
* a candidate whose end lies at the waypoint has nothing left to do, and samples after she
  is there do not count (what passes over a waypoint she has reached is not her way);
* within the horizon's reach of the waypoint (cruise speed x horizon) the horizon itself
  sees the rest -- except the way round a vessel lying stopped: waiting for her opens
  nothing, and a boat bound past one that had berthed 36 m short of her own goal stopped
  and waited for ever, a stop costing less than going round (usv random-2-0659);
* a stand-on vessel bound to keep her course and speed (Rule 17(a)(i)) is not charged for
  keeping them, as in the collision-risk term;
* a vessel lying stopped is passed like a rock, on whichever side is best: no side to keep.

The arbiter works it out only for candidates that can still win (``arbiter.WAY_BACK_FIRST``).
"""

from __future__ import annotations

import math

import numpy as np

from usv_guidance.behaviours.situation import PORT_TOLERANCE_DEG, Situation
from usv_guidance.colregs import Action, EncounterType
from usv_guidance.encounters import CLEAR_CPA_FACTOR, CLEAR_RANGE_FACTOR, RESUME_SAMPLES
from usv_guidance.geometry import turn_deg, wrap_deg_180
from usv_guidance.kernels import resume_gap, turn_tracks
from usv_guidance.behaviours.stand_on import keeps
from usv_guidance.behaviours.waypoint import W_SPEED
from usv_guidance.traffic import Traffic

WAITS = (0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0)   # in horizons


def wait_horizons(s: Situation, meetings, limits, rows: np.ndarray) -> np.ndarray:
    """[C] the least of ``WAITS`` for which holding each candidate that much longer after the
    horizon leaves every meeting of ``meetings`` ((encounter, target index) pairs) ready to
    end, by the encounter book's own test: the closest approach has passed, the range
    exceeds ``CLEAR_RANGE_FACTOR`` x m, a head-on or crossing give-way vessel has the other
    abaft her beam, and turning for the waypoint at the hull's rate, speeding up to cruise
    at its acceleration (sampled over one horizon), keeps the other beyond
    ``CLEAR_CPA_FACTOR`` x m. ``WAITS[-1]`` when none does. Only the candidates ``rows``
    (indices) are worked out; the others get 0."""
    h = s.pred.horizon_s
    m = s.safe_distance_m
    out = np.zeros(len(s.cand.headings_deg))
    k = RESUME_SAMPLES
    dt = h / k
    t = dt * np.arange(1, k + 1)
    t_mid = t - 0.5 * dt
    gx, gy = s.goal_m
    todo = np.asarray(rows, dtype=int)
    # a candidate that ends at the waypoint has arrived: nothing is left to do
    todo = todo[np.hypot(gx - s.pred.east_m[todo, -1], gy - s.pred.north_m[todo, -1]) > 0.01 * m]
    if not len(todo):
        return out
    index = [i for _, i in meetings]
    met = Traffic.of(s.targets).take(index)
    tx, ty, sog, radius = met.east_m, met.north_m, met.sog_mps, met.radius_m
    cog = np.radians(met.cog_deg)
    vx, vy = sog * np.sin(cog), sog * np.cos(cog)
    # Rules 14 and 15: a head-on or crossing give-way meeting ends only with the other abaft the beam
    beam = np.fromiter((enc.type in (EncounterType.HEAD_ON, EncounterType.CROSSING_GIVE_WAY) for enc, _ in meetings),
                       bool, len(meetings))
    # the meetings that forbid a port turn while they last: Rules 14 and 15 until the other is
    # past, and Rule 17(c) for a stand-on vessel acting for a vessel on her port side
    no_port = np.fromiter((sided or (enc.stand_on and enc.action in (Action.RULE17_MAY, Action.RULE17_MUST)
                                     and Situation.on_port_side_at_start(enc))
                           for (enc, _), sided in zip(meetings, beam)), bool, len(meetings))
    # a vessel lying stopped is passed like a rock, on whichever side is best: no side to keep
    lying = s.lies_stopped()[index]
    beam &= ~lying
    no_port &= ~lying
    ref = np.fromiter((enc.ref_heading_deg for enc, _ in meetings), float, len(meetings))
    waits = np.asarray(WAITS)
    # axes: R candidates, W waits, M vessels met, K samples of the turn back
    head = s.cand.headings_deg[todo][:, None]                               # [R, 1]
    rad0 = np.radians(head)
    v0 = s.cand.speeds_mps[todo][:, None]
    ve0, vn0 = v0 * np.sin(rad0), v0 * np.cos(rad0)
    # where each candidate is after the horizon and each wait, held on its course and speed
    ex = s.pred.east_m[todo, -1][:, None] + ve0 * waits[None, :] * h          # [R, W]
    ey = s.pred.north_m[todo, -1][:, None] + vn0 * waits[None, :] * h
    to_goal = np.degrees(np.arctan2(gx - ex, gy - ey))
    delta = np.broadcast_to(turn_deg(head, to_goal), ex.shape)                   # [R, W]
    dist = np.hypot(gx - ex, gy - ey)                                           # she stops at the waypoint
    east, north, under_way = turn_tracks(
        ex.ravel(), ey.ravel(), np.broadcast_to(head, ex.shape).ravel(), np.ascontiguousarray(delta).ravel(),
        np.broadcast_to(v0, ex.shape).ravel(), np.broadcast_to(s.cruise_mps - v0, ex.shape).ravel(), dist.ravel(),
        limits.max_turn_rate_deg_s, limits.max_accel_mps2, t_mid, dt, True)
    east, north, under_way = (a.reshape(ex.shape + (k,)) for a in (east, north, under_way))   # [R, W, K]
    # every vessel met, where the horizon and the wait leave her: [W, M]
    later = h * (1.0 + waits)[:, None]
    qx, qy = tx[None, :] + vx[None, :] * later, ty[None, :] + vy[None, :] * later
    rx, ry = qx[None] - ex[..., None], qy[None] - ey[..., None]                 # [R, W, M] target minus own
    # a way back to port of a meeting that forbids it needs that meeting ended first: passed
    # (the closest approach came within the horizon, or comes within the wait), the range
    # opened, and for Rules 14 and 15 the other abaft the beam
    ended = np.ones(rx.shape, dtype=bool)
    port = (wrap_deg_180(to_goal[..., None] - ref) < -PORT_TOLERANCE_DEG) & no_port    # [R, W, M]
    if port.any():
        wx, wy = vx - ve0[..., None], vy - vn0[..., None]                       # [R, 1, M]
        tcpa_end = -(rx * wx + ry * wy) / np.maximum(wx * wx + wy * wy, 1e-12)
        ended = (s.pred.tcpa_s[np.ix_(todo, index)] < h - 1e-9)[:, None, :] | (tcpa_end <= 0.0)
        ended &= np.hypot(rx, ry) - radius > CLEAR_RANGE_FACTOR * m
        if beam.any():
            rel = (np.degrees(np.arctan2(rx, ry)) - head[..., None]) % 360.0
            ended &= ~beam | ((rel > 90.0) & (rel < 270.0))
    ok = ended | ~port
    # once she is at the waypoint she has arrived: what passes over it after that is not her way
    gap = resume_gap(east, north, under_way, qx, qy, vx, vy, t, radius)         # [R, W, M]
    clear = (ok & (gap >= CLEAR_CPA_FACTOR * m)).all(axis=-1)                   # [R, W]
    out[todo] = np.where(clear.any(axis=1), waits[np.argmax(clear, axis=1)], waits[-1])
    return out


def waiting(s: Situation, rows: np.ndarray | None = None) -> np.ndarray:
    """[C] the cost of the wait the way back would need, for the candidates ``rows`` (indices;
    all when None; 0 for the others)."""
    cost = np.zeros(len(s.cand.headings_deg))
    if s.goal_m is None or s.limits is None or not s.encounters:
        return cost
    # within the horizon's reach of the waypoint the horizon sees the rest -- but not the way
    # round a vessel lying stopped on it: waiting for her opens nothing
    near = math.hypot(s.goal_m[0] - s.own.east_m, s.goal_m[1] - s.own.north_m) < s.cruise_mps * s.pred.horizon_s
    stopped = s.lies_stopped()
    meetings = [(enc, i) for enc, _, i in s.encounters if stopped[i] or not near]
    if not meetings:
        return cost
    rows = np.arange(len(cost)) if rows is None else np.asarray(rows, dtype=int)
    cost = W_SPEED * wait_horizons(s, meetings, s.limits, rows)
    for enc, _ in meetings:
        if s.bound_to_keep(enc):
            cost = np.where(keeps(s, enc), 0.0, cost)
    return cost
