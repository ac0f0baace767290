"""Track metrics: path length, inflection points (the paper's Table 3 measure), turning."""

from __future__ import annotations

import numpy as np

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
