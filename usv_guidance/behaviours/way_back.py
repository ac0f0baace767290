"""The way back: what a manoeuvre leaves to do after the horizon.

Each candidate is one course and speed held over the horizon, and the waypoint behaviour
scores how far it strays from the way to the goal while it is flown. What it leaves behind
is scored by nobody: a stand-on vessel freed by Rule 17 that turns away just enough for the
closest approach to clear m can end up running alongside the other on a near-parallel
course, the goal beyond the other's track. Each step the same choice looks best, the way
back across her bows stays shut, and the meeting never ends (usv random-3-0065 sailed 375 m
east for a 291 m passage). A seaman slows and lets her draw ahead, then goes back astern.

So each candidate is followed one leg further, not flown: from its predicted end, straight
for the waypoint at cruise speed until she is there. That leg may start at once or after a
wait (``WAITS`` x the horizon); the wait is the first one after which the leg keeps every
vessel of an open meeting -- sailing straight on -- as far off as the safety behaviour
asks (``MARGIN`` x m), and does not cross her bow nearer than ``AHEAD_CLEAR`` x m (the
distance at which ``give_way`` stops counting a crossing ahead): a way back that cuts
across the bows of the vessel she has just turned away from is no way back. It costs as much as
lying stopped for that long would cost the waypoint behaviour: ``W_SPEED * wait /
horizon`` (``waypoint.W_SPEED``; a wait of the whole horizon costs as much as a stop over
it), and a leg that no wait up to ``WAITS[-1]`` horizons opens costs that much. A
candidate whose end lies at the waypoint has nothing left to do. A stand-on vessel bound
to keep her course and speed (Rule 17(a)(i)) is not charged for keeping them, as in the
collision-risk term; a vessel lying stopped is kept clear of like a rock and not counted.
"""

from __future__ import annotations

import math

import numpy as np

from usv_guidance.behaviours.situation import MARGIN, Situation
from usv_guidance.behaviours.stand_on import keeps
from usv_guidance.behaviours.waypoint import W_SPEED

WAITS = (0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0)   # in horizons
AHEAD_CLEAR = 3.0   # crossing her bow nearer than this x m is no way back (``give_way``'s "far off")


def wait_horizons(s: Situation, indices: list[int]) -> np.ndarray:
    """[C] the least of ``WAITS`` after which the straight leg from each candidate's end to
    the waypoint keeps the targets ``indices`` at least m off (to the edge of each hull);
    ``WAITS[-1]`` when none does."""
    h = s.pred.horizon_s
    m = s.safe_distance_m
    ex, ey = s.pred.east_m[:, -1][:, None], s.pred.north_m[:, -1][:, None]   # [C, 1]
    gx, gy = s.goal_m
    dist = np.hypot(gx - ex, gy - ey)
    v = max(s.cruise_mps, 1e-6)
    leg_s = dist / v                                                           # [C, 1]
    with np.errstate(invalid="ignore", divide="ignore"):
        ux = np.where(dist > 0, (gx - ex) / dist, 0.0) * v
        uy = np.where(dist > 0, (gy - ey) / dist, 0.0) * v
    waits = np.asarray(WAITS)[None, :] * h                                     # [1, W]
    clear = np.ones((len(ex), len(WAITS)), dtype=bool)
    for i in indices:
        t = s.targets[i]
        rad = math.radians(t.cog_deg)
        vx, vy = t.sog_mps * math.sin(rad), t.sog_mps * math.cos(rad)
        # where she is when the leg starts, relative to the leg's start
        rx = t.east_m + vx * (h + waits) - ex                                  # [C, W]
        ry = t.north_m + vy * (h + waits) - ey
        wx, wy = vx - ux, vy - uy                                              # [C, 1]
        ww = wx * wx + wy * wy
        tau = np.clip(-(rx * wx + ry * wy) / np.maximum(ww, 1e-12), 0.0, leg_s)
        cx, cy = rx + wx * tau, ry + wy * tau          # target minus own at the closest approach
        cpa = np.hypot(cx, cy) - t.radius_m
        ahead = -(cx * math.sin(rad) + cy * math.cos(rad)) > 0   # the own ship forward of her beam
        clear &= (cpa >= MARGIN * m) & ~(ahead & (cpa < AHEAD_CLEAR * m))
    first = np.argmax(clear, axis=1)
    out = np.where(clear.any(axis=1), np.asarray(WAITS)[first], WAITS[-1])
    arrived = dist[:, 0] <= 0.01 * m   # the candidate ends at the waypoint: nothing left to do
    return np.where(arrived, 0.0, out)


def waiting(s: Situation) -> np.ndarray:
    """[C] the cost of the wait the way back would need."""
    cost = np.zeros(len(s.cand.headings_deg))
    if s.goal_m is None or not s.encounters:
        return cost
    stopped = s.lies_stopped()
    meetings = [(enc, i) for enc, _, i in s.encounters if not stopped[i]]
    if not meetings:
        return cost
    cost = W_SPEED * wait_horizons(s, [i for _, i in meetings])
    for enc, _ in meetings:
        if s.bound_to_keep(enc):
            cost = np.where(keeps(s, enc), 0.0, cost)
    return cost
