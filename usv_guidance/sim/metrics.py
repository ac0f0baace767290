"""Track metrics: path length, inflection points (the paper's Table 3 measure), turning."""

from __future__ import annotations

import numpy as np

from usv_guidance.colregs import cpa_tcpa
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


def step_closest_approach(a0, a1, b0, b1, dt_s: float) -> tuple[float, float, tuple, tuple]:
    """Closest approach of two vessels moving in straight lines from ``a0``/``b0`` to ``a1``/``b1``
    (east, north) in ``dt_s``: (separation m, time into the step s, position of a, position of b).
    Sampling only the ends would let two fast vessels pass through each other unseen."""
    rx, ry = b0[0] - a0[0], b0[1] - a0[1]
    vx = ((b1[0] - b0[0]) - (a1[0] - a0[0])) / dt_s
    vy = ((b1[1] - b0[1]) - (a1[1] - a0[1])) / dt_s
    sep, tc = cpa_tcpa(rx, ry, vx, vy, horizon_s=dt_s)
    f = min(max(tc, 0.0), dt_s) / dt_s
    pa = (a0[0] + (a1[0] - a0[0]) * f, a0[1] + (a1[1] - a0[1]) * f)
    pb = (b0[0] + (b1[0] - b0[0]) * f, b0[1] + (b1[1] - b0[1]) * f)
    return sep, f * dt_s, pa, pb
