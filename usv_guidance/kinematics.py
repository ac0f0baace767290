"""Kinematic vessel model, Eq. (1), with bounded turn rate and acceleration.

Two hulls are named here, once, and every default elsewhere points at one of them:

* ``MODEL_BOAT`` (the dataclass defaults): the model boat of the size the paper's
  20 x 20 m scenarios imply (about 2 m): it turns at up to 90 deg/s and changes speed by
  up to 1 m/s each second. Scenarios, the simulator and the evaluation's model scale use it.
* ``SMALL_BOAT``: a real boat of a few metres, 20 deg/s and 0.5 m/s^2 (a small boat's
  rudder and throttle). The daemon plans with it, a mission's chart margin is sized by it,
  and a SITL vessel (``guidance = "mavlink"``) sails with it unless its scenario says
  otherwise, so the daemon's model and the SITL's hull agree by default.

A real boat is described by its own ``VesselLimits``.

One deliberate choice beyond the paper: the position advances with the heading
and speed *after* this step's command has been applied (semi-implicit Euler),
so that the move a planner predicts with :func:`step` is exactly the move the
simulator makes. The paper's Eq. (1) uses the previous speed; with Delta t = 1 s
and the paper's instantaneous grid moves the two agree.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from usv_guidance.geometry import slew, slew_heading_deg
from usv_guidance.limits import MAX_ACCEL_MPS2, MAX_TURN_RATE_DEG_S, MIN_ACCEL_MPS2, MIN_TURN_RATE_DEG_S
from usv_guidance.kernels import candidate_tracks, escape_ranges


@dataclass(frozen=True)
class VesselLimits:
    max_turn_rate_deg_s: float = 90.0
    max_accel_mps2: float = 1.0

    def __post_init__(self) -> None:
        if not (MIN_TURN_RATE_DEG_S <= self.max_turn_rate_deg_s <= MAX_TURN_RATE_DEG_S):
            raise ValueError(f"max_turn_rate_deg_s must be {MIN_TURN_RATE_DEG_S:g} to {MAX_TURN_RATE_DEG_S:g} deg/s, "
                             f"not {self.max_turn_rate_deg_s:g}")
        if not (MIN_ACCEL_MPS2 <= self.max_accel_mps2 <= MAX_ACCEL_MPS2):
            raise ValueError(f"max_accel_mps2 must be {MIN_ACCEL_MPS2:g} to {MAX_ACCEL_MPS2:g} m/s^2, "
                             f"not {self.max_accel_mps2:g}")


def reach_m(fastest_mps: float, dt_s: float, *, factor: float, margin_mps: float, slack_m: float) -> float:
    """How far a vessel can have gone in ``dt_s`` whose speed in play is ``fastest_mps``:
    ``(factor x fastest + margin) x dt + slack`` -- the factor for a current and a wrong speed
    report, the slack for position noise and a late report. The plausibility gate of the own fix
    (``daemon.plausibility``) and of a target's reports (``tracking``) alike."""
    return (factor * fastest_mps + margin_mps) * abs(dt_s) + slack_m


MODEL_BOAT = VesselLimits()
SMALL_BOAT = VesselLimits(max_turn_rate_deg_s=20.0, max_accel_mps2=0.5)


@dataclass(frozen=True)
class KinematicState:
    east_m: float
    north_m: float
    heading_deg: float
    speed_mps: float


def reachable_speed(speed_mps: float, commanded_mps: float, dt_s: float, limits: VesselLimits) -> float:
    """Speed after one step toward ``commanded_mps`` under the acceleration limit (never negative)."""
    return max(0.0, slew(speed_mps, commanded_mps, limits.max_accel_mps2 * dt_s))


def step(
    state: KinematicState,
    commanded_heading_deg: float,
    commanded_speed_mps: float,
    dt_s: float,
    limits: VesselLimits,
) -> KinematicState:
    """Advance one step of ``dt_s`` seconds toward the commanded heading and speed."""
    heading = slew_heading_deg(state.heading_deg, commanded_heading_deg, limits.max_turn_rate_deg_s * dt_s)
    speed = reachable_speed(state.speed_mps, commanded_speed_mps, dt_s, limits)
    rad = math.radians(heading)
    # Eq. (1), east = sin, north = cos in the nautical convention
    east = state.east_m + speed * dt_s * math.sin(rad)
    north = state.north_m + speed * dt_s * math.cos(rad)
    return KinematicState(east, north, heading, speed)


def predict_tracks(state: KinematicState, headings_deg, speeds_mps, limits: VesselLimits, horizon_s: float,
                   samples: int, max_travel_m: float = math.inf):
    """Positions over ``horizon_s`` (``samples`` evenly spaced times) of the vessel commanded to
    each of the courses and speeds (arrays of C): it turns the short way at its full rate
    (``turn_deg``: a reversal to starboard) and changes speed at its acceleration limit, travelling at most
    ``max_travel_m`` (it stops at a waypoint; one for all, or one per course). Returns times [K],
    east [C, K], north [C, K]."""
    headings_deg = np.asarray(headings_deg, dtype=float).reshape(-1)
    c = len(headings_deg)
    speeds_mps = np.asarray(speeds_mps, dtype=float).reshape(c)
    cap = max_travel_m if isinstance(max_travel_m, np.ndarray) and max_travel_m.shape == (c,) else \
        np.array(np.broadcast_to(np.asarray(max_travel_m, dtype=float), (c,)))
    return candidate_tracks(state.east_m, state.north_m, state.heading_deg, state.speed_mps, headings_deg, speeds_mps,
                            cap, limits.max_turn_rate_deg_s, limits.max_accel_mps2, horizon_s, samples)


def straight_positions(east_m, north_m, cog_deg, sog_mps, t_s):
    """[N, K] positions at times ``t_s`` [K] of N vessels holding their course and speed."""
    cog = np.radians(np.asarray(cog_deg, dtype=float))[:, None]
    sog = np.asarray(sog_mps, dtype=float)[:, None]
    t = np.asarray(t_s, dtype=float)[None, :]
    return (np.asarray(east_m, dtype=float)[:, None] + sog * np.sin(cog) * t,
            np.asarray(north_m, dtype=float)[:, None] + sog * np.cos(cog) * t)


ESCAPE_ALTERATIONS_DEG = (-150.0, -120.0, -90.0, -60.0, -30.0, 30.0, 60.0, 90.0, 120.0, 150.0, 180.0)
_ESCAPE_ALTERATIONS = np.asarray(ESCAPE_ALTERATIONS_DEG, dtype=float)


def escape_ranges_m(state: KinematicState, limits: VesselLimits, east_m, north_m, cog_deg, sog_mps,
                    horizon_s: float, radius_m=0.0) -> np.ndarray:
    """[C, N]: the smallest range (to each hull's edge) over ``horizon_s`` to each of N targets,
    for each full alteration of ``ESCAPE_ALTERATIONS_DEG`` begun now.

    The vessel turns at its full rate to each alteration off its heading and holds its speed;
    each target (arrays of N) holds her course and speed."""
    east_m, north_m, cog_deg, sog_mps = (np.atleast_1d(np.asarray(x, dtype=float))
                                         for x in (east_m, north_m, cog_deg, sog_mps))
    radius = (np.full(east_m.shape, float(radius_m)) if np.ndim(radius_m) == 0
              else np.ascontiguousarray(np.broadcast_to(np.asarray(radius_m, dtype=float), east_m.shape)))
    # the least over the horizon and now: the closest approach the prediction gives every candidate
    # (kernels.candidates_approach, uncapped: one compiled call)
    return escape_ranges((state.east_m, state.north_m, state.heading_deg, state.speed_mps), _ESCAPE_ALTERATIONS,
                         (limits.max_turn_rate_deg_s, limits.max_accel_mps2), horizon_s,
                         (east_m, north_m, cog_deg, sog_mps, radius))


def escape_cpa_m(state: KinematicState, limits: VesselLimits, east_m, north_m, cog_deg, sog_mps,
                 horizon_s: float, radius_m=0.0) -> np.ndarray:
    """The widest closest approach that one full alteration, begun now, can open to each target
    (the largest over the alterations of ``escape_ranges_m``). When it falls under the safe
    distance, no manoeuvre of this vessel alone can keep her clear: it is Rule 17(b)'s last
    moment, measured, not estimated."""
    return escape_ranges_m(state, limits, east_m, north_m, cog_deg, sog_mps, horizon_s, radius_m).max(axis=0)


def joint_escape_m(state: KinematicState, limits: VesselLimits, east_m, north_m, cog_deg, sog_mps,
                   horizon_s: float, radius_m=0.0) -> float:
    """The widest closest approach one full alteration can open to *all* the targets at once:
    two ships closing from both quarters can leave no escape while each alone still does."""
    return float(escape_ranges_m(state, limits, east_m, north_m, cog_deg, sog_mps, horizon_s, radius_m)
                 .min(axis=1).max())
