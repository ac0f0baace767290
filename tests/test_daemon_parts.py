"""Connection strings, configuration, the local frame and the Kalman tracker."""

import math

import numpy as np
import pytest

from usv_guidance.cli import main
from usv_guidance.daemon.config import ConfigError, load_config
from usv_guidance.link.endpoints import LinkError, parse_endpoint
from usv_guidance.geo import LocalFrame
from usv_guidance.tracking import Report, Tracker, TrackerParams


@pytest.mark.parametrize("text, kind, host, port", [
    ("udpin:0.0.0.0:14550", "udpin", "0.0.0.0", 14550),
    ("udpout:127.0.0.1:14551", "udpout", "127.0.0.1", 14551),
    ("tcp:127.0.0.1:5760", "tcp", "127.0.0.1", 5760),
    ("udp:127.0.0.1:14550", "udpin", "127.0.0.1", 14550),
], ids=str)
def test_connection_strings(text, kind, host, port):
    ep = parse_endpoint(text)
    assert (ep.kind, ep.host, ep.port) == (kind, host, port)
    assert parse_endpoint(ep.url) == ep


def test_serial_and_bad_connection_strings():
    ep = parse_endpoint("/dev/ttyUSB0", baud=115200)
    assert (ep.kind, ep.device, ep.baud, ep.url) == ("serial", "/dev/ttyUSB0", 115200, "/dev/ttyUSB0")
    for bad, words in [("udpin:14550", "expected udpin:HOST:PORT"), ("udpin:h:abc", "not a number"),
                       ("udpin:h:70000", "out of range"), ("http://x", "not a connection string"), ("", "empty")]:
        with pytest.raises(LinkError, match=words):
            parse_endpoint(bad)


def test_run_refuses_bad_input_with_one_line(tmp_path, capsys):
    assert main(["run", "--connect", "udpin:nowhere"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--connect" in err and "udpin:HOST:PORT" in err
    cfg = tmp_path / "c.toml"
    cfg.write_text("safe_distance = 30\n")
    assert main(["run", "--connect", "udpin:127.0.0.1:14999", "--config", str(cfg)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{cfg}: safe_distance: unknown key" in err
    assert main(["run", "--connect", "udpin:127.0.0.1:14999", "--mission", str(tmp_path / "none.toml")]) == 2
    assert "file not found" in capsys.readouterr().err


@pytest.mark.parametrize("text,says", [
    ("max_turn_rate_deg_s = 1e-300\n", "max_turn_rate_deg_s must be 0.05 to 3600 deg/s, not 1e-300"),
    ("max_accel_mps2 = 1e-9\n", "max_accel_mps2 must be 0.0001 to 100 m/s^2, not 1e-09"),
])
def test_a_config_that_asks_the_impossible_of_the_planner_or_the_hull_is_one_line_and_exit_2(tmp_path, capsys,
                                                                                              text, says):
    """Issue 31: n_headings = 1e7 took 1 GB and 43 s a step; a turn rate of 1e-300 was taken
    silently."""
    cfg = tmp_path / "c.toml"
    cfg.write_text(text)
    assert main(["run", "--connect", "udpin:127.0.0.1:14999", "--config", str(cfg)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(cfg) in err and says in err, err


def test_config_file_then_flags_win(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text("safe_distance_m = 30.0\nrate_hz = 5\nescape = \"virtual\"\n")
    c = load_config(cfg, safe_distance_m=80.0, rate_hz=None)
    assert (c.safe_distance_m, c.rate_hz, c.planner.escape) == (80.0, 5, "virtual")
    cfg.write_text("rate_hz = \"fast\"\n")
    with pytest.raises(ConfigError, match="rate_hz: has the wrong type"):
        load_config(cfg)


def test_local_frame_round_trip_and_scale():
    f = LocalFrame(59.9, 10.7)
    assert f.geodetic2enu(59.9, 10.7) == pytest.approx((0.0, 0.0), abs=1e-6)
    from pyproj import Geod

    # distances from the origin are geodesic distances (azimuthal equidistant)
    for lat, lon in [(59.9 + 1 / 60, 10.7), (59.93, 10.76), (59.88, 10.65)]:
        az, _, dist = Geod(ellps="WGS84").inv(10.7, 59.9, lon, lat)
        e, n = f.geodetic2enu(lat, lon)
        assert math.hypot(e, n) == pytest.approx(dist, abs=1e-3)
        assert math.degrees(math.atan2(e, n)) % 360 == pytest.approx(az % 360, abs=1e-6)
    rng = np.random.default_rng(3)
    for e, n in rng.uniform(-5000, 5000, (20, 2)):
        lat, lon = f.enu2geodetic(e, n)
        assert f.geodetic2enu(lat, lon) == pytest.approx((e, n), abs=1e-6)
    with pytest.raises(Exception, match="valid lat, lon"):
        LocalFrame(95.0, 0.0)


def test_tracker_smooths_noise_and_predicts():
    rng = np.random.default_rng(5)
    tr = Tracker(TrackerParams(pos_sigma_m=5.0))
    for k in range(30):  # a ship at 4 m/s due east, reports every 5 s with 5 m noise
        t = 5.0 * k
        tr.update(Report("A", t, 4.0 * t + rng.normal(0, 5), 100 + rng.normal(0, 5), 90.0, 4.0))
    (tgt,) = tr.targets(150.0)
    assert tgt.east_m == pytest.approx(600.0, abs=8.0) and tgt.north_m == pytest.approx(100.0, abs=8.0)
    assert tgt.cog_deg == pytest.approx(90.0, abs=3.0) and tgt.sog_mps == pytest.approx(4.0, abs=0.3)


def test_tracker_gates_outliers_restarts_and_expires():
    """A report 90 m off her track, 2 s on, is one she could have sailed to but not one her
    filter expects: an outlier; three in a row restart the track there."""
    tr = Tracker(TrackerParams(timeout_s=60.0, max_outliers=3))
    for k in range(5):
        tr.update(Report("A", 2.0 * k, 0.0, 2.0 * k, 0.0, 1.0))
    assert tr.update(Report("A", 10.0, 90.0, 10.0, 0.0, 1.0)) == "outlier"
    (tgt,) = tr.targets(10.0)
    assert abs(tgt.east_m) < 10
    assert tr.update(Report("A", 12.0, 90.0, 12.0, 0.0, 1.0)) == "outlier"
    assert tr.update(Report("A", 14.0, 90.0, 14.0, 0.0, 1.0)) == "restarted"  # the old track was wrong
    assert tr.targets(14.0)[0].east_m == pytest.approx(90.0)
    assert tr.update(Report("A", 13.0, 90.0, 13.0)) == "stale"
    assert tr.update(Report("B", 14.0, math.nan, 0.0)) == "non-finite"
    assert tr.targets(14.0 + 61.0) == [] and tr.stats.expired == 1


def test_a_report_she_cannot_have_sailed_to_is_a_second_place_for_her_not_her_new_track():
    """Issue 31: reports for a ferry's MMSI from 5 km away restarted her track there and she
    passed the boat at 10 m. Now the far report opens a second hypothesis; both are targets,
    each report goes to the one it can belong to, and the near one is never given up for the
    far one: when the far reports stop, the near one confirms itself and the far one goes."""
    from usv_guidance.tracking import SECOND

    tr = Tracker(TrackerParams(confirm_reports=5))
    tr.reference_m = (0.0, -300.0)                    # the own ship, 300 m south of the ferry
    t = 0.0
    for k in range(5):                                # the ferry, heading south at 4 m/s
        t = 2.0 * k
        tr.update(Report("F", t, 0.0, -4.0 * t, 180.0, 4.0))
    spoofed = [tr.update(Report("F", t + 0.5 + 2.0 * k, 5000.0, 0.0, 0.0, 0.0)) for k in range(3)]
    assert spoofed == ["conflict", "updated", "updated"]      # opened once, then followed there
    assert tr.stats.conflicts == 1 and set(tr.tracks) == {"F", "F" + SECOND}
    ids = {x.target_id: x for x in tr.targets(t + 5.0)}
    assert ids["F"].east_m == pytest.approx(0.0, abs=5.0) and ids["F" + SECOND].east_m == pytest.approx(5000.0, abs=5.0)
    # the spoof goes on at a high rate while the real ferry is silent for 30 s: she is kept
    for k in range(30):
        assert tr.update(Report("F", t + 6.0 + k, 5000.0, 0.0, 0.0, 0.0)) == "updated"
    assert "F" in tr.tracks and tr.stats.settled == 0
    # the ferry's reports go on, the spoof stops: after five of hers the far one is given up
    t = t + 36.0
    for k in range(5):
        assert tr.update(Report("F", t + 2.0 * k, 0.0, -4.0 * (t + 2.0 * k), 180.0, 4.0)) == "updated"
    assert set(tr.tracks) == {"F"} and tr.stats.settled == 1
    # a real vessel far off, a ghost near: the near one is kept, and the far one takes the id back
    # only once the near one has gone quiet for five of the far one's reports and is the farther
    tr2 = Tracker(TrackerParams(confirm_reports=5))
    tr2.reference_m = (0.0, 0.0)
    tr2.update(Report("G", 0.0, 50.0, 0.0, 0.0, 0.0))          # near: first heard
    tr2.update(Report("G", 1.0, 4000.0, 0.0, 0.0, 0.0))        # far: the second hypothesis
    for k in range(10):
        tr2.update(Report("G", 2.0 + k, 4000.0, 0.0, 0.0, 0.0))
    assert set(tr2.tracks) == {"G", "G" + SECOND}              # the near one is never given up for it
    # her first place expired, her second kept: a far report begins the free one, not over the kept one
    tr3 = Tracker(TrackerParams(timeout_s=60.0))
    tr3.reference_m = (0.0, 0.0)                               # the first place is the nearer: never settled away
    tr3.update(Report("H", 0.0, 0.0, 0.0, 0.0, 0.0))
    tr3.update(Report("H", 1.0, 4000.0, 0.0, 0.0, 0.0))         # second place
    for k in range(70):
        tr3.update(Report("H", 2.0 + k, 4000.0, 0.0, 0.0, 0.0))
    tr3.targets(72.0)                                           # the first one expires here
    assert set(tr3.tracks) == {"H" + SECOND}
    assert tr3.update(Report("H", 72.5, 4000.0, 0.0, 0.0, 0.0)) == "updated"   # hers: not a new vessel
    assert set(tr3.tracks) == {"H" + SECOND}
    assert tr3.update(Report("H", 73.0, -4000.0, 0.0, 0.0, 0.0)) == "conflict"
    assert set(tr3.tracks) == {"H", "H" + SECOND} and tr3.tracks["H" + SECOND].state[0] == pytest.approx(4000.0)


def test_tracker_position_only_reports():
    tr = Tracker()
    for k in range(10):
        tr.update(Report("A", 10.0 * k, 0.0, 30.0 * k))  # no COG/SOG: velocity learnt from positions
    (tgt,) = tr.targets(90.0)
    assert tgt.sog_mps == pytest.approx(3.0, abs=0.3) and tgt.cog_deg == pytest.approx(0.0, abs=5.0)


def test_link_sequencer_numbers_each_link_on_its_own_and_wraps():
    from usv_guidance.link.mav import LinkSequencer, encoder, mavlink

    mav, rx = encoder(1, 1), [encoder(255, 190), encoder(255, 190)]
    seq = LinkSequencer(2)
    got = {0: [], 1: []}
    for k in range(300):
        links = (0, 1) if k % 3 == 0 else (0,)        # every third packet goes on both links
        msg = mav.heartbeat_encode(mavlink.MAV_TYPE_SURFACE_BOAT, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 0, 0)
        for link in links:
            for m in rx[link].parse_buffer(seq.pack(mav, msg, link)) or []:
                got[link].append(m.get_seq())
    assert got[0] == [k % 256 for k in range(300)]     # no gap on link 0: 0 % loss
    assert got[1] == [k % 256 for k in range(100)]     # link 1 counts only its own packets


def test_long_statustexts_go_out_in_chunks_that_join_again():
    from usv_guidance.daemon import outbound
    from usv_guidance.link.mav import encoder

    mav, rx = encoder(1, 191), encoder(255, 190)
    short = outbound.statustexts(mav, "clear of 257000001 (head-on)", "info", 7)
    assert len(short) == 1 and short[0].id == 0
    text = "crossing-give-way with 257000002: alter to starboard; starboard 35 deg, CPA 62 m"
    msgs = [rx.parse_buffer(m.pack(mav))[0] for m in outbound.statustexts(mav, text, "notice", 7)]
    assert [(m.id, m.chunk_seq) for m in msgs] == [(7, 0), (7, 1)]
    assert "".join(m.text for m in msgs) == text
    exact = "x" * 100                                        # fills its chunks: closed by an empty one
    assert [len(m.text) for m in outbound.statustexts(mav, exact, "info", 8)] == [50, 50, 0]


def test_a_full_tracker_gives_up_the_farthest_and_never_the_nearest():
    from usv_guidance.tracking import Report, Tracker, TrackerParams

    tr = Tracker(TrackerParams(max_tracks=100))
    tr.reference_m = (0.0, 0.0)
    tr.update(Report("near", 0.0, 200.0, 0.0, 270.0, 4.0))
    for k in range(1000):       # farther and farther, then one near newcomer
        tr.update(Report(f"far{k}", 1.0, 1000.0 + 10.0 * k, 0.0, 0.0, 1.0))
    assert tr.update(Report("newcomer", 2.0, 0.0, 300.0, 180.0, 4.0)) == "created"
    assert len(tr.tracks) <= 100
    assert {"near", "newcomer"} <= set(tr.tracks)
    # room is made a tenth at a time: the 89 nearest far ones always stay, the newest may wait
    assert {f"far{k}" for k in range(89)} <= set(tr.tracks)
    assert tr.stats.evicted == 1002 - len(tr.tracks)
    # a far newcomer goes at the next making of room, the near ship never
    tr.update(Report("far-away", 3.0, 90_000.0, 0.0, 0.0, 1.0))
    for k in range(20):
        tr.update(Report(f"late{k}", 4.0, 5000.0 + k, 0.0, 0.0, 1.0))
    assert "far-away" not in tr.tracks and "near" in tr.tracks and "newcomer" in tr.tracks


def test_ais_vessel_turn_rate_reaches_the_track():
    """AIS_VESSEL's turn_rate (ddeg/s) is the track's rate of turn, unless the flags say it is
    not valid or gives its sign only; the track is then predicted along it."""
    from pymavlink.dialects.v20 import ardupilotmega as mavlink

    from usv_guidance.daemon.inbound import ais_vessel

    class Msg:
        MMSI, lat, lon, COG, heading, velocity, tslc = 257000001, 599000000, 107000000, 9000, 9000, 500, 0
        turn_rate = 15
        navigational_status = type = dimension_bow = dimension_stern = dimension_port = dimension_starboard = 0
        name = b""
        flags = mavlink.AIS_FLAGS_VALID_COG | mavlink.AIS_FLAGS_VALID_VELOCITY | mavlink.AIS_FLAGS_VALID_TURN_RATE

    position, _, _ = ais_vessel(Msg)
    assert position.rot_deg_s == pytest.approx(1.5)
    Msg.flags |= mavlink.AIS_FLAGS_TURN_RATE_SIGN_ONLY
    assert ais_vessel(Msg)[0].rot_deg_s is None
    Msg.flags = mavlink.AIS_FLAGS_VALID_COG | mavlink.AIS_FLAGS_VALID_VELOCITY
    assert ais_vessel(Msg)[0].rot_deg_s is None
