"""Angles and planar geometry in the nautical convention (0 = north, clockwise).

The only implementations of angle wrapping, bearings and heading vectors in the
package: everything else calls these.
"""

from __future__ import annotations

import math

import numpy as np


def wrap_deg_360(angle_deg):
    """Wrap an angle (scalar or array) to [0, 360)."""
    if isinstance(angle_deg, (int, float)):
        wrapped = math.fmod(angle_deg, 360.0)
        wrapped = wrapped + 360.0 if wrapped < 0 else wrapped
        return 0.0 if wrapped >= 360.0 else wrapped
    wrapped = np.mod(angle_deg, 360.0)
    # np.mod(-1e-17, 360) == 360.0 in floating point; fold it back to 0.
    wrapped = np.where(wrapped >= 360.0, 0.0, wrapped)
    return float(wrapped) if np.ndim(wrapped) == 0 else wrapped


def wrap_deg_180(angle_deg):
    """Wrap an angle (scalar or array) to [-180, 180)."""
    if type(angle_deg) is np.ndarray and angle_deg.ndim and angle_deg.dtype.char == "d":   # the decision's hot path
        return np.mod(angle_deg + 180.0, 360.0) - 180.0
    if isinstance(angle_deg, (int, float)):
        return wrap_deg_360(angle_deg + 180.0) - 180.0
    wrapped = np.mod(np.asarray(angle_deg, dtype=float) + 180.0, 360.0) - 180.0
    return float(wrapped) if np.ndim(wrapped) == 0 else wrapped


_atan2 = np.frompyfunc(math.atan2, 2, 1)


def atan2_deg(y, x):
    """``degrees(atan2(y, x))`` elementwise (arrays), with the C library's atan2 -- Python's
    ``math.atan2``, and numba's in the compiled kernels. NumPy's ``arctan2`` is a different,
    vectorised routine on a CPU with AVX-512 (it differs from the C library's in about 2.5 % of
    values; on a CPU without, it *is* the C library's): an angle taken with it would make a
    decision, or a verdict, depend on the machine."""
    return np.degrees(np.asarray(_atan2(y, x), dtype=np.float64))


def bearing_deg(d_east_m, d_north_m):
    """Bearing of the vector (d_east, d_north), degrees in [0, 360), 0 = north (the C library's
    atan2 for scalars and arrays alike: ``atan2_deg``)."""
    if isinstance(d_east_m, (int, float)) and isinstance(d_north_m, (int, float)):
        return wrap_deg_360(math.degrees(math.atan2(d_east_m, d_north_m)))
    return wrap_deg_360(atan2_deg(d_east_m, d_north_m))


def heading_to_unit(heading_deg):
    """Unit vector (east, north) of a heading: (sin h, cos h)."""
    rad = np.radians(heading_deg)
    return np.sin(rad), np.cos(rad)


def velocity_en(heading_deg: float, speed_mps: float) -> tuple[float, float]:
    """Velocity (east, north) in m/s of a vessel on ``heading_deg`` at ``speed_mps``."""
    rad = math.radians(heading_deg)
    return speed_mps * math.sin(rad), speed_mps * math.cos(rad)


def segment_distance(p, a, b) -> float:
    """Distance from point ``p`` to the segment ``a``-``b`` (2-D, any unit)."""
    ab = (b[0] - a[0], b[1] - a[1])
    L2 = ab[0] ** 2 + ab[1] ** 2
    u = 0.0 if L2 == 0 else max(0.0, min(1.0, ((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / L2))
    return math.hypot(p[0] - a[0] - u * ab[0], p[1] - a[1] - u * ab[1])


def slew(current: float, commanded: float, max_step: float) -> float:
    """Move ``current`` toward ``commanded`` by at most ``max_step`` (scalars)."""
    delta = commanded - current
    if delta > max_step:
        return current + max_step
    if delta < -max_step:
        return current - max_step
    return commanded


from usv_guidance.kernels.constants import REVERSAL_TOL_DEG  # noqa: E402 (one definition, with the kernels)


def turn_deg(current_deg, commanded_deg):
    """The turn (deg, + to starboard) from ``current_deg`` to ``commanded_deg`` the short way,
    scalar or array; an exact reversal is a turn to starboard, as ArduPilot's ``wrap_180``
    takes it ((-180, 180]). The simulator's hull (``slew_heading_deg``) and every prediction
    of it turn by this one rule: a reversal predicted one way and flown the other would make
    a boat commanded about alternate between two headings."""
    if isinstance(commanded_deg, (int, float)) and isinstance(current_deg, (int, float)):
        delta = wrap_deg_180(commanded_deg - current_deg)   # plain floats: the simulator's hot path
        return 180.0 if delta <= -180.0 + REVERSAL_TOL_DEG else delta
    delta = wrap_deg_180(np.asarray(commanded_deg, dtype=float) - current_deg)
    delta = np.where(delta <= -180.0 + REVERSAL_TOL_DEG, 180.0, delta)
    return float(delta) if np.ndim(delta) == 0 else delta


def slew_heading_deg(current_deg: float, commanded_deg: float, max_step_deg: float) -> float:
    """Turn from ``current_deg`` toward ``commanded_deg`` the short way (``turn_deg``), by at
    most ``max_step_deg``."""
    return wrap_deg_360(current_deg + max(-max_step_deg, min(max_step_deg, turn_deg(current_deg, commanded_deg))))
