import math

import numpy as np
import pytest

from usv_guidance.geometry import (atan2_deg, bearing_deg, heading_to_unit, slew_heading_deg, velocity_en, wrap_deg_180,
                                   wrap_deg_360)


@pytest.mark.parametrize("a, expected", [(0, 0), (360, 0), (-1, 359), (725, 5), (-1e-17, 0.0)], ids=str)
def test_wrap_360(a, expected):
    assert wrap_deg_360(a) == pytest.approx(expected)
    assert 0 <= wrap_deg_360(a) < 360


@pytest.mark.parametrize("a, expected", [(180, -180), (-180, -180), (190, -170), (-190, 170), (359, -1)], ids=str)
def test_wrap_180(a, expected):
    assert wrap_deg_180(a) == pytest.approx(expected)


@pytest.mark.parametrize("de, dn, expected", [(0, 1, 0), (1, 0, 90), (0, -1, 180), (-1, 0, 270), (1, 1, 45)], ids=str)
def test_bearing_is_nautical(de, dn, expected):
    assert bearing_deg(de, dn) == pytest.approx(expected)


def test_heading_unit_and_velocity_round_trip():
    for h in np.linspace(0, 359, 37):
        e, n = heading_to_unit(h)
        assert bearing_deg(e, n) == pytest.approx(h, abs=1e-9)
        ve, vn = velocity_en(h, 2.0)
        assert math.hypot(ve, vn) == pytest.approx(2.0)


@pytest.mark.parametrize("cur, cmd, step, expected", [
    (350, 10, 90, 10),      # the short way across north
    (10, 350, 5, 5),
    (0, 180.0, 90, 90),     # exactly reciprocal: to starboard, as ArduPilot's wrap_180 takes it
    (60, 240, 15, 75),
    (45, 225.0000001, 15, 60),
    (45, 225.1, 15, 30),    # a hair past a reversal the short way is to port
    (45, 45, 90, 45),
], ids=str)
def test_slew_heading_short_way(cur, cmd, step, expected):
    assert slew_heading_deg(cur, cmd, step) == pytest.approx(expected)


def test_the_hull_and_its_prediction_turn_a_reversal_the_same_way():
    """usv random-2-0018: the prediction took a reversal to starboard and the simulated hull
    to port, so a boat commanded about from 60 deg turned to 45, was commanded about from
    there (now to starboard), turned back to 60, and so on for 250 s."""
    from usv_guidance.kinematics import KinematicState, VesselLimits, predict_tracks, step

    lim = VesselLimits(max_turn_rate_deg_s=15.0, max_accel_mps2=0.5)
    for heading in (0.0, 60.0, 45.0, 359.0):
        s = KinematicState(0.0, 0.0, heading, 2.0)
        _, east, north = predict_tracks(s, [heading + 180.0], [2.0], lim, 4.0, 4)
        flown = [s := step(s, heading + 180.0, 2.0, 1.0, lim) for _ in range(4)]
        assert [x.heading_deg for x in flown] == pytest.approx([(heading + 15.0 * k) % 360 for k in (1, 2, 3, 4)])
        # both turned to starboard: the predicted track lies on the starboard side of the old course
        rad = math.radians(heading)
        assert (east[0, -1] * math.cos(rad) - north[0, -1] * math.sin(rad)) > 0
        assert (flown[-1].east_m * math.cos(rad) - flown[-1].north_m * math.sin(rad)) > 0


def test_atan2_deg_is_the_c_library_s_for_arrays_too():
    """NumPy's arctan2 is its own vectorised routine on a CPU with AVX-512, and differs from
    the C library's in a few per cent of values: bearings on arrays (the way back's, the judge's,
    the metrics') must not depend on the machine, and the compiled twins use the C library's."""
    rng = np.random.default_rng(5)
    y = rng.normal(size=5000) * rng.choice([1e-3, 1.0, 1e3], 5000)
    x = rng.normal(size=5000) * rng.choice([1e-3, 1.0, 1e3], 5000)
    y[:6], x[:6] = [0.0, -0.0, 0.0, 1.0, np.nan, np.inf], [0.0, 0.0, -0.0, np.inf, 1.0, np.inf]
    got = atan2_deg(y, x)
    want = np.array([math.degrees(math.atan2(a, b)) for a, b in zip(y, x)])
    number = ~np.isnan(want)
    assert np.array_equal(got, want, equal_nan=True) and np.array_equal(np.signbit(got[number]), np.signbit(want[number]))
    assert atan2_deg(y.reshape(50, 100), x.reshape(50, 100)).shape == (50, 100)
    # and a bearing of an array is the bearing of each of its values
    assert bearing_deg(y[6:200], x[6:200]).tolist() == [bearing_deg(float(a), float(b)) for a, b in zip(y[6:200], x[6:200])]
