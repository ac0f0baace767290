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
