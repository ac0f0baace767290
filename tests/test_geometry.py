import math

import numpy as np
import pytest

from usv_guidance.geometry import bearing_deg, heading_to_unit, slew_heading_deg, velocity_en, wrap_deg_180, wrap_deg_360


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
    (0, 180.0, 90, 270),    # exactly reciprocal: wrap_deg_180(180) = -180, so it turns to port
    (45, 45, 90, 45),
], ids=str)
def test_slew_heading_short_way(cur, cmd, step, expected):
    assert slew_heading_deg(cur, cmd, step) == pytest.approx(expected)
