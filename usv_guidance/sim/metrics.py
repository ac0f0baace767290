"""Track metrics: path length, inflection points (the paper's Table 3 measure), turning."""

from __future__ import annotations

import numpy as np

from usv_guidance.kernels import pairs_closest_approach
from usv_guidance.kernels.constants import MIN_TURN_DEG
from usv_guidance.geometry import bearing_deg, wrap_deg_180

#: course changes below this are "collinear" (numerical noise, not a turn)
COLLINEAR_TOL_DEG = 1.0


def _legs(points) -> np.ndarray:
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(pts) < 2:
        return np.empty((0, 2))
    steps = np.diff(pts, axis=0)
    return steps[np.hypot(steps[:, 0], steps[:, 1]) > 1e-9]  # standing still is not a leg


def path_length_m(points) -> float:
    legs = _legs(points)
    return float(np.hypot(legs[:, 0], legs[:, 1]).sum()) if len(legs) else 0.0


def course_changes_deg(points) -> np.ndarray:
    legs = _legs(points)
    if len(legs) < 2:
        return np.empty(0)
    courses = bearing_deg(legs[:, 0], legs[:, 1])
    return np.abs(wrap_deg_180(np.diff(courses)))


def inflection_points(points, tol_deg: float = COLLINEAR_TOL_DEG) -> int:
    """Vertices of the polyline where the course changes by more than ``tol_deg``.

    Collinear points are merged, repeated points (the vessel stopped) dropped,
    start and end excluded.
    """
    return int((course_changes_deg(points) > tol_deg).sum())


def total_turn_deg(points) -> float:
    return float(course_changes_deg(points).sum())


def steps_closest_approach(before, after, i, j, dt_s: float):
    """Closest approach within one step of every pair (``i``[P], ``j``[P] index the vessels)
    moving in straight lines from ``before`` to ``after`` ([n] of (east, north)) in ``dt_s``:
    separations [P] (m), times into the step [P] (s), and the positions of vessel i and of
    vessel j there (each a pair of [P] arrays, east and north). Sampling only the ends would let
    two fast vessels pass through each other unseen."""
    b = np.asarray(before, dtype=float).reshape(-1, 2)
    a = np.asarray(after, dtype=float).reshape(-1, 2)
    sep, tc, pax, pay, pbx, pby = pairs_closest_approach(b[:, 0], b[:, 1], a[:, 0], a[:, 1],
                                                         np.asarray(i, dtype=np.int64), np.asarray(j, dtype=np.int64),
                                                         dt_s)
    return sep, tc, (pax, pay), (pbx, pby)


def step_closest_approach(a0, a1, b0, b1, dt_s: float) -> tuple[float, float, tuple, tuple]:
    """``steps_closest_approach`` of one pair, vessel a from ``a0`` to ``a1`` and b from ``b0`` to
    ``b1``: (separation m, time into the step s, position of a, position of b)."""
    sep, tc, pa, pb = steps_closest_approach([a0, b0], [a1, b1], [0], [1], dt_s)
    return float(sep[0]), float(tc[0]), (float(pa[0][0]), float(pa[1][0])), (float(pb[0][0]), float(pb[1][0]))


#: a turn of the hull is one run of heading changes of one sign totalling at least this
REVERSAL_MIN_TURN_DEG = MIN_TURN_DEG


def turns(track) -> list[tuple[float, float]]:
    """The hull's turns from a track (rows ``[t_s, east, north, heading_deg, speed]``): each
    run of heading changes of one sign, as (start time s, total deg, + = starboard); a step
    with no change ends a run."""
    rows = np.asarray(track, dtype=float).reshape(-1, 5)
    out: list[tuple[float, float]] = []
    start, total = 0.0, 0.0
    for k in range(1, len(rows)):
        d = float(wrap_deg_180(rows[k, 3] - rows[k - 1, 3]))
        if d != 0.0 and total != 0.0 and (d > 0) == (total > 0):
            total += d
            continue
        if total != 0.0:
            out.append((start, total))
        start, total = float(rows[k - 1, 0]), d
    if total != 0.0:
        out.append((start, total))
    return out


def reversals(track, manoeuvre_s: float, min_turn_deg: float = REVERSAL_MIN_TURN_DEG) -> int:
    """How often the hull turned back: a turn of at least ``min_turn_deg`` followed by one of
    at least as much the other way that begins within one manoeuvre time (``timing``) of the
    first's start -- an alteration not held, the alternation of issue 29 (60 -> 30 -> 90 deg
    within 6 s). A turn back after the meeting has passed comes later than that."""
    big = [(t, a) for t, a in turns(track) if abs(a) >= min_turn_deg]
    return sum(1 for (t0, a0), (t1, a1) in zip(big, big[1:]) if (a0 > 0) != (a1 > 0) and t1 - t0 < manoeuvre_s)


#: a command that moves at least this far from the one before is an alteration (Rule 8(b)'s
#: "readily apparent" alteration, ``Steadiness.APPARENT_DEG``) ...
FLIP_FLOP_AWAY_DEG = 30.0
#: ... and the next one that comes back within this of it undoes it (``REVERSAL_MIN_TURN_DEG``)
FLIP_FLOP_BACK_DEG = REVERSAL_MIN_TURN_DEG


def flip_flop(last: tuple[float, ...], heading_deg: float) -> tuple[tuple[float, ...], int]:
    """The commanded course alternating from one control step to the next: ``last`` (at most
    the two commands before, oldest first) and this step's ``heading_deg`` -> (the two to keep,
    1 when this command undoes the last: that one moved at least ``FLIP_FLOP_AWAY_DEG`` off the
    command before it and this one is back within ``FLIP_FLOP_BACK_DEG`` of that, else 0).
    The hull, turning at its rate, follows neither; what ``reversals`` sees of it is muted, so
    this counts the decision layer's own alternation (issue 29's 60 -> 30 -> 60 deg)."""
    out = 0
    if len(last) == 2:
        away = abs(float(wrap_deg_180(last[1] - last[0])))
        back = abs(float(wrap_deg_180(heading_deg - last[0])))
        out = int(away >= FLIP_FLOP_AWAY_DEG and back <= FLIP_FLOP_BACK_DEG)
    return (*last[-1:], heading_deg), out
