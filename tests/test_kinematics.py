import math

import pytest

from usv_guidance.kinematics import KinematicState, VesselLimits, step


def test_straight_line_eq1_nautical():
    s = KinematicState(0.0, 0.0, 90.0, 2.0)
    n = step(s, 90.0, 2.0, 1.0, VesselLimits())
    assert (n.east_m, n.north_m) == pytest.approx((2.0, 0.0), abs=1e-12)


def test_turn_rate_and_acceleration_bounded():
    lim = VesselLimits(max_turn_rate_deg_s=30.0, max_accel_mps2=0.5)
    s = KinematicState(0.0, 0.0, 0.0, 1.0)
    n = step(s, 180.0, 3.0, 1.0, lim)
    assert n.heading_deg == pytest.approx(30.0) or n.heading_deg == pytest.approx(330.0)
    assert n.speed_mps == pytest.approx(1.5)
    stop = step(KinematicState(0, 0, 0, 1.0), 0.0, 0.0, 1.0, lim)
    assert stop.speed_mps == pytest.approx(0.5)
    assert stop.north_m == pytest.approx(0.5)  # moved with the speed after braking


def test_limits_must_be_positive():
    with pytest.raises(ValueError):
        VesselLimits(max_turn_rate_deg_s=0.0)
    assert math.isfinite(VesselLimits().max_accel_mps2)


def test_escape_is_never_wider_than_the_present_range_and_a_far_target_is_escaped_by_turning_away():
    from usv_guidance.kinematics import escape_cpa_m

    own = KinematicState(0.0, 0.0, 0.0, 1.0)
    lim = VesselLimits(90.0, 1.0)
    # a rock-still target 10 m astern: sailing on away from it keeps it at 10 m
    assert escape_cpa_m(own, lim, 0.0, -10.0, 0.0, 0.0, 10.0)[0] == pytest.approx(10.0)
    # one 10 m ahead is closed a little by any turn at 90 deg/s (the arc carries the boat on)
    assert 8.0 < escape_cpa_m(own, lim, 0.0, 10.0, 0.0, 0.0, 10.0)[0] < 10.0
    # a fast ship dead astern, 6 m off, overtaking at twice the speed: no turn keeps her off 6 m
    best = escape_cpa_m(own, lim, 0.0, -6.0, 0.0, 2.0, 20.0)[0]
    assert 0.0 < best < 6.0


def test_two_ships_from_both_quarters_can_leave_no_joint_escape_where_each_alone_leaves_one():
    from usv_guidance.kinematics import escape_cpa_m, joint_escape_m

    own = KinematicState(0.0, -14.6, 0.0, 1.03)
    lim = VesselLimits(90.0, 1.0)
    args = ([-3.3, 4.9], [-21.4, -20.8], [10.7, 346.1], [1.77, 1.53], 10.8)
    single = escape_cpa_m(own, lim, *args)
    joint = joint_escape_m(own, lim, *args)
    assert (single >= 3.0).all() and joint < 3.0
    assert joint <= single.min()


@pytest.mark.parametrize("seed", range(6))
def test_escape_ranges_are_the_prediction_s_closest_approaches_and_now(seed):
    """escape_ranges_m takes its closest approaches from the prediction's kernel (the closed form,
    uncapped, at her present speed): exactly its numbers, the present range included, less each
    hull's radius (NaN where a target's position or motion is NaN)."""
    import numpy as np

    from usv_guidance import kernels
    from usv_guidance.kinematics import ESCAPE_ALTERATIONS_DEG, escape_ranges_m

    rng = np.random.default_rng(seed)
    n = 7
    state = KinematicState(float(rng.uniform(-100, 100)), float(rng.uniform(-100, 100)), float(rng.uniform(0, 360)),
                           float(rng.uniform(0, 6)))
    limits = VesselLimits(max_turn_rate_deg_s=float(rng.uniform(1, 10)), max_accel_mps2=0.2)
    te, tn = rng.uniform(-800, 800, n), rng.uniform(-800, 800, n)
    cog, sog, radius = rng.uniform(0, 360, n), rng.uniform(0, 6, n), rng.uniform(0, 30, n)
    te[0], sog[1] = np.nan, np.nan
    te[2], tn[2], cog[2], sog[2] = state.east_m + 300.0, state.north_m, 90.0, 20.0   # opening: closest now
    got = escape_ranges_m(state, limits, te, tn, cog, sog, 240.0, radius)
    heads = state.heading_deg + np.asarray(ESCAPE_ALTERATIONS_DEG)
    want = kernels.candidates_approach((state.east_m, state.north_m, state.heading_deg, state.speed_mps), heads,
                                       np.full(len(heads), state.speed_mps), np.full(len(heads), np.inf),
                                       (limits.max_turn_rate_deg_s, limits.max_accel_mps2), 240.0,
                                       (te, tn, cog, sog, radius), 0.0)[0]
    assert got.shape == (len(heads), n)
    assert np.array_equal(got, want, equal_nan=True)
    assert np.isnan(got[:, :2]).all() and np.isfinite(got[:, 2:]).all()
    assert np.allclose(got[:, 2], np.hypot(300.0, 0.0) - radius[2])
    # no target is further than its present range, and one radius for all, as the callers without hulls give it
    assert (got[:, 2:] <= np.hypot(state.east_m - te, state.north_m - tn)[None, 2:] - radius[None, 2:] + 1e-9).all()
    zero = escape_ranges_m(state, limits, te, tn, cog, sog, 240.0)
    assert np.allclose(zero, got + radius[None, :], equal_nan=True)
