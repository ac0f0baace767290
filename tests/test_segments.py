"""The prediction in closed form (``kernels.segments``): each candidate's path as chords, and per
segment and target the closest approach and the time inside m solved exactly -- held to dense
sampling of the same motion within the chords' stated error, and to worked geometry."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from usv_guidance import kernels
from usv_guidance.kernels.segments import ACCEL_PIECES, MAX_SEGMENTS, TURN_CHORD_DEG

DENSE = 20000


def dense_approach(own, heads, speeds, cap, hull, horizon_s, targets, m):
    """The reference: the same motion sampled DENSE times over the horizon (the planner's own
    midpoint integration, ``candidate_tracks``), every range taken, and now included."""
    e0, n0, h0, v0 = own
    te, tn, cog, sog, radius = targets
    t, east, north = kernels.candidate_tracks(e0, n0, h0, v0, heads, speeds, cap, hull[0], hull[1], horizon_s, DENSE)
    t = np.concatenate([[0.0], t])
    east = np.concatenate([np.full((len(heads), 1), e0), east], axis=1)
    north = np.concatenate([np.full((len(heads), 1), n0), north], axis=1)
    rad = np.radians(cog)
    pe = te[:, None] + (sog * np.sin(rad))[:, None] * t[None]
    pn = tn[:, None] + (sog * np.cos(rad))[:, None] * t[None]
    d = np.hypot(east[:, None, :] - pe[None], north[:, None, :] - pn[None]) - radius[None, :, None]   # [C, N, K+1]
    cpa = d.min(axis=2)
    fill = np.maximum(0.0, 1.0 - d / m)
    intrusion = (0.5 * (fill[..., 1:] + fill[..., :-1])).sum(axis=2) * (t[1] - t[0]) / horizon_s   # trapezoid
    return cpa, intrusion, t, d


finite = dict(allow_nan=False, allow_infinity=False)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2 ** 31 - 1), scale=st.sampled_from([0.05, 1.0, 20.0]),
       turn_rate=st.floats(1.0, 90.0, **finite), accel=st.floats(0.02, 1.0, **finite),
       v0=st.floats(0.0, 6.0, **finite), capped=st.booleans())
def test_closed_form_agrees_with_dense_sampling_within_the_chords_error(seed, scale, turn_rate, accel, v0, capped):
    """At model, USV and ship scale (``scale`` stretches distances and times alike), for any turn
    rate and acceleration: the closed form's closest approach and intrusion are those of dense
    sampling within the chords' stated error (``chord_error_bound_m``) and the sampling's own."""
    rng = np.random.default_rng(seed)
    c, n = 12, 6
    horizon = 120.0 * scale ** 0.5
    v0 = v0 * scale ** 0.5
    accel = accel
    heads = rng.uniform(-200, 560, c)
    heads[0] = 180.0                        # a reversal
    speeds = rng.uniform(0, 6, c) * scale ** 0.5
    speeds[1] = 0.0                          # she stops
    cap = np.full(c, np.inf)
    if capped:
        cap = rng.uniform(0, 300, c) * scale
        cap[2] = 0.0                         # at the waypoint now
    m = float(rng.uniform(10, 100)) * scale
    te, tn = rng.uniform(-400, 400, n) * scale, rng.uniform(-400, 400, n) * scale
    cog, sog = rng.uniform(0, 360, n), rng.uniform(0, 6, n) * scale ** 0.5
    radius = rng.uniform(0, 20, n) * scale
    own = (float(rng.uniform(-50, 50)) * scale, float(rng.uniform(-50, 50)) * scale, float(rng.uniform(0, 360)), v0)
    hull, targets = (turn_rate, accel), (te, tn, cog, sog, radius)
    cpa, tcpa, rel_e, rel_n, intrusion, now = kernels.candidates_approach(own, heads, speeds, cap, hull, horizon,
                                                                          targets, m)
    ref_cpa, ref_intrusion, t, d = dense_approach(own, heads, speeds, cap, hull, horizon, targets, m)
    err = kernels.chord_error_bound_m(v0, speeds, hull)[:, None]
    v_rel = max(v0, speeds.max()) + sog.max()
    dt = horizon / DENSE
    sampling = v_rel * dt + 1e-9 * (1.0 + np.abs(ref_cpa))      # dense sampling's own gap and the midpoint's error
    assert (np.abs(cpa - ref_cpa) <= err + sampling).all(), np.abs(cpa - ref_cpa - err - sampling).max()
    assert (np.abs(intrusion - ref_intrusion) <= (err + sampling) / m + 2 * v_rel * dt / m + 1e-12).all()
    # the closest approach is where it says: own minus target there, at tcpa within the horizon
    assert np.allclose(np.hypot(rel_e, rel_n) - radius[None, :], cpa, rtol=0, atol=1e-9 * (1 + np.abs(cpa).max()))
    assert ((tcpa >= 0) & (tcpa <= horizon)).all()
    k = np.clip(np.rint(tcpa / dt).astype(int), 0, len(t) - 1)
    at = np.take_along_axis(d, k[..., None], axis=2)[..., 0]
    assert (at <= cpa + err + 2 * sampling).all()
    assert np.allclose(now, np.hypot(own[0] - te, own[1] - tn) - radius)


def straight_targets(*rows):
    a = np.array(rows, dtype=float).reshape(-1, 5).T
    return tuple(np.ascontiguousarray(x) for x in a)


def test_head_on_worked_by_hand():
    """Own ship north at 2 m/s, a ship 100 m ahead southbound at 2 m/s, hull radius 5 m, m = 30 m:
    they meet at 25 s (cpa -5 m), inside reach 35 m from 16.25 s to 33.75 s; the intrusion is
    2 * integral_0^8.75 (35 - 4u) / 30 du / 60 s = 0.170139 (mean over the 60 s horizon)."""
    cpa, tcpa, _, _, intr, now = kernels.candidates_approach(
        (0.0, 0.0, 0.0, 2.0), np.array([0.0]), np.array([2.0]), np.array([np.inf]), (20.0, 0.5), 60.0,
        straight_targets((0.0, 100.0, 180.0, 2.0, 5.0)), 30.0)
    assert cpa[0, 0] == pytest.approx(-5.0, abs=1e-9) and tcpa[0, 0] == pytest.approx(25.0, abs=1e-9)
    assert intr[0, 0] == pytest.approx(2 * (35 * 8.75 - 2 * 8.75 ** 2) / 30 / 60, rel=1e-12)
    assert now[0] == pytest.approx(95.0)


def test_a_turn_s_chords_end_on_the_arc_and_a_cap_stops_her_there():
    """A 90 deg turn to starboard at 10 deg/s and 3 m/s: the chords' ends lie on the circle of
    radius v / omega about the turn's centre, each at most TURN_CHORD_DEG of heading long; a
    straight course capped at 50 m ends exactly 50 m on, and lies still from then on."""
    t0, pe, pn, ve, vn, count = kernels.candidate_segments((0.0, 0.0, 0.0, 3.0), np.array([90.0, 0.0]),
                                                           np.array([3.0, 3.0]), np.array([np.inf, 50.0]),
                                                           (10.0, 0.5), 60.0)
    radius = 3.0 / math.radians(10.0)
    turn_s = 9.0
    ends = [k for k in range(1, count[0]) if t0[0, k] <= turn_s + 1e-9]
    assert len(ends) == math.ceil(90 / TURN_CHORD_DEG)
    for k in ends:                                   # centre of the turn: (radius, 0)
        assert math.hypot(pe[0, k] - radius, pn[0, k]) == pytest.approx(radius, rel=1e-12)
        assert t0[0, k] - t0[0, k - 1] <= TURN_CHORD_DEG / 10.0 + 1e-9
    assert ve[0, count[0] - 1] == pytest.approx(3.0) and vn[0, count[0] - 1] == pytest.approx(0.0, abs=1e-12)
    last = count[1] - 1
    assert t0[1, last] == pytest.approx(50.0 / 3.0) and pn[1, last] == pytest.approx(50.0)
    assert ve[1, last] == vn[1, last] == 0.0


def test_the_segments_are_few_and_the_stated_error_is_small():
    """A reversal while stopping is the longest path: every chord, every piece, the stop and the
    rest; the bound for a 10 kn ship at 2 deg/s and a 4 kn USV at 20 deg/s is 1.3 m and 5 cm."""
    _, _, _, _, _, count = kernels.candidate_segments((0.0, 0.0, 0.0, 5.0), np.array([180.0, 10.0, 0.0]),
                                                      np.array([0.0, 5.0, 5.0]), np.full(3, np.inf), (2.0, 0.05), 600.0)
    # 12 chords of 7.5 s, the slowing's pieces at 25, 50, (75: a chord's end too) and 100 s, the rest to 600 s
    assert count[0] == math.ceil(180 / TURN_CHORD_DEG) + ACCEL_PIECES - 1 + 1 == 16 <= MAX_SEGMENTS
    assert count[1] == 2 and count[2] == 1
    ship = kernels.chord_error_bound_m(5.14, np.array([5.14]), (2.0, 0.05))[0]
    usv = kernels.chord_error_bound_m(2.06, np.array([2.06]), (20.0, 0.5))[0]
    assert ship == pytest.approx(1.3, abs=0.05) and usv == pytest.approx(0.05, abs=0.005)


def test_a_nan_target_is_nan_and_the_others_are_not():
    te, tn, cog, sog, radius = straight_targets((0.0, 100.0, 180.0, 2.0, 5.0), (50.0, 50.0, 270.0, np.nan, 5.0))
    cpa, tcpa, _, _, intr, _ = kernels.candidates_approach((0.0, 0.0, 0.0, 2.0), np.array([0.0, 45.0]),
                                                           np.array([2.0, 1.0]), np.full(2, np.inf), (20.0, 0.5), 60.0,
                                                           (te, tn, cog, sog, radius), 30.0)
    assert np.isnan(cpa[:, 1]).all() and np.isnan(intr[:, 1]).all() and np.isfinite(cpa[:, 0]).all()
