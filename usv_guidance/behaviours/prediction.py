"""Candidate manoeuvres and their predicted outcomes: the scenarios of a scenario-based MPC.

A candidate is a course and a speed (SB-MPC's "control behaviour": Johansen et al. 2016).
Each is simulated over the horizon with the vessel's own limits -- it turns toward the
course at its full turn rate and changes speed at its acceleration limit -- against
every target sailing straight at its present course and speed. The own ship stops at
its waypoint (the planner never overshoots one), so its predicted travel is capped at
the distance to it. The result, per candidate and target, is the closest approach
within the horizon and its time, how deep and how long it stays inside the safe distance
(the intrusion), and per candidate the time at which the path would first touch a rock or
leave the chart.

The targets are met in closed form (``kernels.segments``: the path as straight chords, each
segment's closest approach and time inside m solved exactly, issue 29); the chart is met by
samples of the same motion at most half a cell apart (a rock cannot slip between them), which
the waypoint's and the way back's terms read too.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from usv_guidance.grid import OccupancyGrid
from usv_guidance.kernels import candidates_approach, distinct_courses, first_off_water
from usv_guidance.kinematics import KinematicState, VesselLimits, predict_tracks
from usv_guidance.messages import OwnShip, Target
from usv_guidance.traffic import Traffic

MIN_SAMPLES = 40
MAX_SAMPLES = 240


@dataclass(frozen=True)
class Candidates:
    headings_deg: np.ndarray    # [C] absolute courses, nautical
    speed_factors: np.ndarray   # [C] fractions of the cruise speed
    speeds_mps: np.ndarray      # [C]


@dataclass(frozen=True)
class Prediction:
    """What each candidate leads to over ``horizon_s`` (C candidates, N targets)."""

    times_s: np.ndarray         # [K]
    east_m: np.ndarray          # [C, K]
    north_m: np.ndarray         # [C, K]
    cpa_m: np.ndarray           # [C, N], to the edge of each target's hull
    tcpa_s: np.ndarray          # [C, N]
    rel_east_at_cpa_m: np.ndarray   # [C, N] own minus target at the closest approach
    rel_north_at_cpa_m: np.ndarray  # [C, N]
    t_ground_s: np.ndarray      # [C], inf when the path stays in free water
    horizon_s: float
    intrusion: np.ndarray | None = None   # [C, N] mean over the horizon of max(0, 1 - (range - radius) / m)
    range_m: np.ndarray | None = None     # [N] the present range, to the edge of each target's hull


def make_candidates(base_deg: float, offsets_deg: Sequence[float], extra_deg: Sequence[float],
                    speed_factors: Sequence[float], cruise_mps: float) -> Candidates:
    """Every course ``base + offset`` and each ``extra`` course, at every speed factor; no course
    within half a degree of one already there (``kernels.distinct_courses``)."""
    heads = distinct_courses(np.array([base_deg + o for o in offsets_deg] + [float(h) for h in extra_deg], dtype=float))
    factors = np.array(speed_factors, dtype=float)
    ff = np.repeat(factors[None, :], len(heads), axis=0).ravel()   # every speed for each course in turn: [course, speed]
    return Candidates(np.repeat(heads, len(factors)), ff, ff * cruise_mps)


def predict(own: OwnShip, cand: Candidates, limits: VesselLimits, targets: Sequence[Target], horizon_s: float,
            grid: OccupancyGrid | None, *, max_travel_m: float | np.ndarray = math.inf, ground_within_s: float | None = None,
            safe_distance_m: float | None = None) -> Prediction:
    """Simulate every candidate against every target (vectorised over both): the targets in
    closed form, the chart on the samples."""
    v_max = max(float(cand.speeds_mps.max(initial=0.0)), own.speed_mps, 1e-6)
    k = MIN_SAMPLES
    if grid is not None:  # sample at most half a cell apart, so a rock cannot slip between samples
        k = int(min(MAX_SAMPLES, max(MIN_SAMPLES, math.ceil(v_max * horizon_s / (0.5 * grid.cell_size_m)))))
    dt = horizon_s / k
    state = KinematicState(own.east_m, own.north_m, own.heading_deg, own.speed_mps)
    t, east, north = predict_tracks(state, cand.headings_deg, cand.speeds_mps, limits, horizon_s, k, max_travel_m)

    tr = Traffic.of(targets)
    if len(tr):
        cap = (max_travel_m if isinstance(max_travel_m, np.ndarray) and max_travel_m.shape == cand.headings_deg.shape
               else np.full(cand.headings_deg.shape, float(max_travel_m)))
        cpa, tcpa, rel_e, rel_n, intrusion, range_m = candidates_approach(
            (own.east_m, own.north_m, own.heading_deg, own.speed_mps), cand.headings_deg, cand.speeds_mps, cap,
            (limits.max_turn_rate_deg_s, limits.max_accel_mps2), horizon_s,
            (tr.east_m, tr.north_m, tr.cog_deg, tr.sog_mps, tr.radius_m), safe_distance_m or 0.0)
        # intrusion (when safe_distance_m is given): how deep, and how long, each candidate stays inside it
    else:
        cpa = tcpa = rel_e = rel_n = np.zeros((len(cand.headings_deg), 0))
        intrusion = None
        range_m = np.zeros(0)

    t_ground = np.full(len(cand.headings_deg), np.inf)
    if grid is not None:
        within = horizon_s if ground_within_s is None else min(horizon_s, ground_within_s)
        kk = max(1, int(math.ceil(within / dt)))
        first = first_off_water(grid.occupied, east, north, kk, grid.origin_m, grid.cell_size_m)
        t_ground = np.where(first >= 0, t[np.maximum(first, 0)], np.inf)
    return Prediction(t, east, north, cpa, tcpa, rel_e, rel_n, t_ground, horizon_s, intrusion, range_m)
