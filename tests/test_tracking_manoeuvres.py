"""Issue 29: a tracker that follows manoeuvres -- a 60 deg turn seen through AIS (ITU-R M.1371
intervals, 10 m position noise, 2 deg COG, 0.1 m/s SOG, 1-3 s late) is followed within one
reporting interval of the turn's end, at the tracker's default parameters (the daemon's)."""

import math

import numpy as np
import pytest

from usv_guidance.sea.ais_channel import AisChannel
from usv_guidance.sea.spec import SeaSpec
from usv_guidance.tracking import Report, Tracker


def _turn(class_b: bool, speed_mps: float, seed: int, turn_deg: float = 60.0, rate_deg_s: float = 3.0):
    """(seconds after the turn's end, course error deg, position error m) at each second."""
    spec = SeaSpec(ais_class_b_fraction=1.0 if class_b else 0.0, ais_loss_fraction=0.0)
    channel = AisChannel(spec, np.random.default_rng(seed), ["T", "OWN"], ["OWN"])
    tracker = Tracker()
    e = n = h = 0.0
    start, end = 100.0, 100.0 + turn_deg / rate_deg_s
    out = []
    for k in range(0, 260):
        t = float(k)
        rot = rate_deg_s if start <= t < end else 0.0
        channel.transmit(t, [Report("T", t, e, n, h, speed_mps, rot_deg_s=rot),
                             Report("OWN", t, 0.0, -5000.0, 0.0, 0.0, rot_deg_s=0.0)])
        for report in channel.deliver("OWN", t):
            tracker.update(report)
        seen = tracker.traffic(t)
        if t >= end:
            err = abs((float(seen.cog_deg[0]) - h + 180.0) % 360.0 - 180.0)
            out.append((t - end, err, math.hypot(float(seen.east_m[0]) - e, float(seen.north_m[0]) - n)))
        h = (h + rot) % 360.0
        e += speed_mps * math.sin(math.radians(h))
        n += speed_mps * math.cos(math.radians(h))
    return out, tracker


@pytest.mark.parametrize("class_b", [False, True])
@pytest.mark.parametrize("speed_mps", [2.0, 5.14])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_60_deg_turn_is_followed_within_one_reporting_interval(class_b, speed_mps, seed):
    interval_s = 30.0 if class_b else 10.0
    latency_s = 3.0
    after, tracker = _turn(class_b, speed_mps, seed)
    settled = [(dt, err, pos) for dt, err, pos in after if dt >= interval_s + latency_s]
    assert max(err for _, err, _ in settled) < 10.0             # her course, within 10 deg
    assert max(pos for _, _, pos in settled) < 4.0 * 10.0       # her position, within 4 sigma of a report


def test_a_class_a_turn_is_predicted_along_its_reported_rate_of_turn():
    """Between two reports a turning Class A ship is carried along her ROT: her course now is
    her reported course plus the turn since, not her course at the report."""
    tracker = Tracker()
    tracker.update(Report("T", 0.0, 0.0, 0.0, 0.0, 5.0, rot_deg_s=3.0))
    seen = tracker.traffic(5.0)
    assert float(seen.cog_deg[0]) == pytest.approx(15.0)
    radius = 5.0 / math.radians(3.0)                             # on the arc, not straight ahead
    assert float(seen.east_m[0]) == pytest.approx(radius * (1.0 - math.cos(math.radians(15.0))))
    assert float(seen.north_m[0]) == pytest.approx(radius * math.sin(math.radians(15.0)))
    late = tracker.traffic(40.0)                                 # the turn is carried on for 10 s only
    assert float(late.cog_deg[0]) == pytest.approx(30.0)


def test_a_report_that_cannot_be_the_tracked_velocity_is_taken_as_a_manoeuvre():
    tracker = Tracker()
    for k in range(4):                                           # 10 kn north, reports 10 s apart
        tracker.update(Report("T", 10.0 * k, 0.0, 51.4 * k, 0.0, 5.14))
    assert tracker.stats.manoeuvres == 0
    # 10 s on she reports 90 deg: she turned hard to starboard since her last report
    tracker.update(Report("T", 40.0, 20.0, 51.4 * 3 + 40.0, 90.0, 5.14))
    assert tracker.stats.manoeuvres == 1
    seen = tracker.traffic(40.0)
    assert abs(float(seen.cog_deg[0]) - 90.0) < 5.0 and abs(float(seen.sog_mps[0]) - 5.14) < 0.3


def test_the_room_kept_grows_with_the_reporting_interval_and_the_age_and_holds_still_between():
    """A target's radius (added to the safe distance) is her hull plus 2 sigma of where she
    may be by her next report: a few metres on 10 s reports, more on 30 s ones and once she
    is overdue; still between two reports; at most ``max_uncertainty_m``."""
    from usv_guidance.tracking import TrackerParams

    def radius(tracker, t):
        return float(tracker.traffic(t).radius_m[0])

    tracker = Tracker()
    for k in range(3):
        tracker.update(Report("T", 10.0 * k, 0.0, 30.0 * k, 0.0, 3.0, length_m=20.0))
    fresh = radius(tracker, 20.0)
    assert 10.0 < fresh < 10.0 + 2.0 * 10.0                         # hull 10 m, within 2 sigma of the AIS noise
    assert radius(tracker, 29.0) == pytest.approx(fresh)           # holds still until the next is due
    overdue = radius(tracker, 60.0)                                 # 40 s with no report
    assert overdue > fresh + 10.0
    tracker.update(Report("T", 50.0, 0.0, 150.0, 0.0, 3.0))
    slow = radius(tracker, 50.0)                                    # she reports every 30 s now
    assert fresh < slow < overdue
    capped = Tracker(TrackerParams(max_uncertainty_m=5.0))
    for k in range(3):
        capped.update(Report("T", 30.0 * k, 0.0, 90.0 * k, 0.0, 3.0, length_m=20.0))
    assert radius(capped, 200.0) == pytest.approx(10.0 + 5.0)


def test_the_position_ellipse_is_the_filter_s_covariance_with_its_axes_and_direction():
    """A track known to 10 m east-west and 5 m north-south has a 10 x 5 m ellipse whose major
    axis points east (090); rotated by a correlation, the axis turns (045 when east and north
    err together); carried forward, her velocity's uncertainty widens it."""
    import numpy as np

    from usv_guidance.tracking import Report, Tracker

    tr = Tracker()
    tr.update(Report("a", 0.0, 0.0, 0.0, 0.0, 5.0))
    track = tr.tracks["a"]
    track.kf.P = np.diag([100.0, 25.0, 0.0, 0.0])
    major, minor, towards = track.position_ellipse(0.0, 0.0)
    assert (major, minor, towards) == (pytest.approx(10.0), pytest.approx(5.0), pytest.approx(90.0))
    track.kf.P = np.array([[50.0, 40.0, 0, 0], [40.0, 50.0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]])
    major, minor, towards = track.position_ellipse(0.0, 0.0)
    assert (major, minor, towards) == (pytest.approx(90.0 ** 0.5), pytest.approx(10.0 ** 0.5), pytest.approx(45.0))
    track.kf.P = np.diag([1.0, 1.0, 4.0, 0.0])       # her east speed known to 2 m/s: 10 s on, 20 m east-west
    major, minor, towards = track.position_ellipse(10.0, 0.0)
    assert major == pytest.approx(401.0 ** 0.5) and minor == pytest.approx(1.0) and towards == pytest.approx(90.0)
