"""MAVProxy, the ArduPilot ground station, against the SITL and the daemon (127.0.0.1 only).

Each test types into MAVProxy as an operator would and checks what the vehicle did."""

import json
import re
import time

import pytest
from pymavlink import mavutil
from e2e import LONG_RUN, SHORT_RUN, MavProxy, daemon, free_port, sitl

pytestmark = pytest.mark.slow
pytest.importorskip("MAVProxy")


@pytest.fixture
def world(tmp_path):
    scenario = tmp_path / "long.toml"
    scenario.write_text(LONG_RUN)
    procs = []

    def start(*, with_daemon: bool, speedup: float = 5.0):
        gcs_port, daemon_port = free_port(), free_port()
        record = tmp_path / "record.json"
        outs = [gcs_port, daemon_port] if with_daemon else [gcs_port]
        s = sitl(tmp_path, scenario, outs, speedup=speedup, record=record)
        procs.append(s)
        if with_daemon:
            procs.append(daemon(tmp_path, [daemon_port], scenario))
        # with the daemon about, MAVProxy is told to show every component's words, as the
        # README says an operator should start it (it prints its target component's only)
        extra = ("--target-system", "1", "--target-component", "0") if with_daemon else ()
        mp = MavProxy(gcs_port, tmp_path / "mavproxy.log", *extra)
        procs.append(mp)
        assert mp.expect(r"online system 1|Detected vehicle 1:1", 20.0), mp.text
        return mp, s, record

    yield start
    for p in reversed(procs):
        p.stop()


def stop_and_read(s, record):
    s.stop()
    return json.loads(record.read_text())


def test_param_fetch_set_and_link_quality(world):
    mp, s, record = world(with_daemon=False)
    assert mp.expect(r"Received (\d+) parameters", 20.0), mp.text
    mark = mp.cmd("param set WP_SPEED 3")
    time.sleep(1.0)
    mark = mp.cmd("param show WP_SPEED")
    assert mp.expect(r"WP_SPEED\s+3\.0", 5.0, mark), mp.text[mark:]
    time.sleep(2.0)
    mark = mp.cmd("link")
    found = mp.expect(r"(\d+\.\d)% loss", 5.0, mark)
    assert found and float(found.group(1)) < 1.0, mp.text[mark:]
    assert "fence breach" not in mp.text


def test_version_at_mavproxy_gets_the_autopilot_version_as_rovers(world):
    """Issue 31: MAVProxy's `version` (MAV_CMD_REQUEST_MESSAGE for AUTOPILOT_VERSION) was refused.
    The AUTOPILOT_VERSION comes back to MAVProxy (which prints no REQUEST_MESSAGE acks; the ack's
    address is checked in test_sitl_autopilot), carrying the version the SITL claims (4.5.0,
    ArduPilot's encoding) and MAVLink 2 among its capabilities."""
    mp, s, record = world(with_daemon=False)
    mp.cmd("version")
    found = None
    for _ in range(20):
        time.sleep(0.5)
        mark = mp.cmd("status AUTOPILOT_VERSION")
        found = mp.expect(r"capabilities : (\d+), flight_sw_version : (\d+)", 1.0, mark)
        if found:
            break
    assert found, mp.text
    assert int(found.group(2)) >> 8 == 0x040500                  # major 4, minor 5, patch 0
    assert int(found.group(1)) & mavutil.mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2


PLAIN_WPL = """QGC WPL 110
0\t1\t0\t16\t0\t0\t0\t0\t59.8919000\t10.7000000\t0\t1
1\t0\t3\t16\t0\t0\t0\t0\t59.9000000\t10.7000000\t0\t1
"""


def test_param_set_wp_speed_changes_the_auto_speed(world, tmp_path):
    """A mission with no DO_CHANGE_SPEED sails at WP_SPEED: 1.5 m/s once set (the boat's
    CRUISE_SPEED is 3)."""
    mp, s, record = world(with_daemon=False)
    assert mp.expect(r"Received (\d+) parameters", 20.0), mp.text
    path = tmp_path / "plain.txt"
    path.write_text(PLAIN_WPL)
    mark = mp.cmd(f"wp load {path}")
    assert mp.expect(r"Loaded 2 waypoints in", 20.0, mark), mp.text[mark:]
    mp.cmd("param set WP_SPEED 1.5")
    time.sleep(1.0)
    mark = mp.cmd("param show WP_SPEED")
    assert mp.expect(r"WP_SPEED\s+1\.5", 5.0, mark), mp.text[mark:]
    mp.cmd("arm throttle")
    assert mp.expect("ARMED", 10.0), mp.text
    mark = mp.cmd("mode AUTO")
    assert mp.expect("Mode AUTO", 10.0, mark), mp.text[mark:]
    time.sleep(4.0)                                                 # 20 s simulated at speedup 5
    rec = stop_and_read(s, record)
    t_auto = next(t for t, m in rec["modes"] if m == "AUTO")
    speeds = [r[4] for r in rec["vessels"][0]["track"] if r[0] > t_auto + 6.0]   # past the acceleration
    assert speeds and all(abs(v - 1.5) < 0.05 for v in speeds), speeds


@pytest.mark.parametrize("takeover", ["HOLD", "MANUAL", "disarm"])
def test_the_daemon_obeys_an_operator_at_mavproxy_and_resumes_on_guided(world, takeover):
    mp, s, record = world(with_daemon=True)
    assert mp.expect(r"Mode GUIDED", 30.0), mp.text             # the daemon armed and engaged, once
    time.sleep(2.0)
    mp.cmd("disarm force" if takeover == "disarm" else f"mode {takeover}")
    assert mp.expect("DISARMED" if takeover == "disarm" else f"Mode {takeover}", 10.0), mp.text
    time.sleep(8.0)                                             # 40 s simulated at speedup 5
    if takeover == "disarm":
        mp.cmd("arm throttle")
        assert mp.expect("ARMED", 10.0), mp.text
    else:
        mp.cmd("mode GUIDED")
    time.sleep(4.0)
    rec = stop_and_read(s, record)
    modes = rec["modes"]
    said = [text for _, comp, text in rec["received_texts"] if comp == 191]
    assert any(text.startswith("operator has the boat") for text in said), said
    assert "AP: operator has the boat" in mp.text, mp.text   # the operator read it at his ground station
    assert any("resuming" in text for text in said), said
    times = rec["guided_setpoint_times_s"]
    if takeover == "disarm":   # the mode stays GUIDED: the autopilot's own words time the disarm and re-arm
        ap_said = rec["autopilot_said"]
        t_off = next(t for t, text in ap_said if text == "Disarmed")
        t_back = next(t for t, text in ap_said if text == "Armed" and t > t_off)   # the operator's, not ours
        assert [m for _, m in modes] == ["GUIDED"], modes
    else:
        t_off = next(t for t, m in modes if m == takeover)
        t_guided = [t for t, m in modes if m == "GUIDED"]
        assert len(t_guided) == 2, modes                        # the daemon's engage, the operator's return
        t_back = t_guided[1]
    quiet = [t for t in times if t_off + 1.0 < t < t_back]
    assert not quiet and t_back - t_off >= 30.0, (quiet[:3], t_off, t_back)
    assert any(t > t_back for t in times)                       # the mission resumed


def test_guided_to_a_point_then_rtl_home_and_wp_set(world):
    from usv_guidance.geo import LocalFrame

    mp, s, record = world(with_daemon=False, speedup=10.0)
    frame = LocalFrame(59.9, 10.7)                                   # LONG_RUN's geo_origin
    lat, lon = frame.enu2geodetic(100.0, -800.0)                     # 141 m from the start (0, -900)
    mp.cmd("arm throttle")
    assert mp.expect("ARMED", 10.0), mp.text
    mp.cmd("mode GUIDED")
    assert mp.expect("Mode GUIDED", 10.0), mp.text
    mark = mp.cmd(f"guided {lat:.7f} {lon:.7f} 0")
    assert mp.expect("Reached destination", 30.0, mark), mp.text[mark:]
    mark = mp.cmd("mode RTL")
    assert mp.expect("Mode RTL", 10.0, mark) and mp.expect("Reached destination", 30.0, mark), mp.text[mark:]
    mark = mp.cmd("wp set 3")
    assert mp.expect(r"DO_SET_MISSION_CURRENT: ACCEPTED", 10.0, mark), mp.text[mark:]
    time.sleep(1.5)                                                 # 15 s simulated: she has stopped at home
    rec = stop_and_read(s, record)
    track = rec["vessels"][0]["track"]
    d_point = min(((r[1] - 100.0) ** 2 + (r[2] + 800.0) ** 2) ** 0.5 for r in track)
    last = track[-1]
    assert d_point <= 3.0, d_point                                   # WP_RADIUS 2 m, sampled at 2 Hz
    assert ((last[1] - 0.0) ** 2 + (last[2] + 900.0) ** 2) ** 0.5 <= 3.0 and last[4] < 0.1


MISSION_WPL = """QGC WPL 110
0\t1\t0\t16\t0\t0\t0\t0\t59.8919000\t10.7000000\t0\t1
1\t0\t3\t178\t1\t2.5\t-1\t0\t0\t0\t0\t1
2\t0\t3\t16\t0\t3\t0\t0\t59.8950000\t10.7010000\t0\t1
3\t0\t3\t18\t2\t0\t15\t0\t59.8960000\t10.7020000\t0\t1
4\t0\t3\t177\t2\t2\t0\t0\t0\t0\t0\t1
5\t0\t3\t16\t5\t0\t0\t0\t59.8970000\t10.7000000\t0\t1
"""
FENCE_WPL = """QGC WPL 110
0\t0\t0\t5001\t4\t0\t0\t0\t59.8900000\t10.6900000\t0\t1
1\t0\t0\t5001\t4\t0\t0\t0\t59.8900000\t10.7100000\t0\t1
2\t0\t0\t5001\t4\t0\t0\t0\t59.9100000\t10.7100000\t0\t1
3\t0\t0\t5001\t4\t0\t0\t0\t59.9100000\t10.6900000\t0\t1
4\t0\t0\t5004\t30\t0\t0\t0\t59.8990000\t10.7050000\t0\t1
"""
RALLY_WPL = """QGC WPL 110
0\t0\t3\t5100\t0\t0\t0\t0\t59.8930000\t10.7030000\t5\t1
1\t0\t3\t5100\t0\t0\t0\t0\t59.8940000\t10.6980000\t5\t1
"""


def wpl_rows(text):
    """(command, frame, p1..p4, lat, lon, alt) of each item of a QGC WPL 110 text."""
    out = []
    for line in text.splitlines()[1:]:
        f = line.split("\t")
        out.append((int(f[3]), int(f[2]), *(round(float(x), 1) for x in f[4:8]), round(float(f[8]), 7),
                    round(float(f[9]), 7), round(float(f[10]), 1)))
    return out


LISTED = re.compile(r"^(\d+) (\d+) (-?[\d.]+) (-?[\d.]+) (-?[\d.]+) p1=(-?[\d.]+) p2=(-?[\d.]+) p3=(-?[\d.]+) "
                    r"p4=(-?[\d.]+) cur=\d+ auto=\d+$", re.M)


def test_wp_fence_and_rally_load_then_list_give_the_same_items(world, tmp_path):
    """What an operator loads from a file (``wp load``, ``fence load``, ``rally load``) is what
    ``list`` reads back from the vehicle, item for item: three stores of their own."""
    mp, s, record = world(with_daemon=False)
    for kind, text in (("wp", MISSION_WPL), ("fence", FENCE_WPL), ("rally", RALLY_WPL)):
        path = tmp_path / f"{kind}.txt"
        path.write_text(text)
        n = len(text.splitlines()) - 1
        mark = mp.cmd(f"{kind} load {path}")
        assert mp.expect(rf"Loaded {n} [\w ]+ in", 20.0, mark), mp.text[mark:]   # every item sent and taken
        mark = mp.cmd(f"{kind} list")
        assert mp.expect(r"Saved [\w ]+ to", 20.0, mark), mp.text[mark:]
        listed = []
        for g in LISTED.finditer(mp.text[mark:]):
            lat, lon = float(g.group(3)), float(g.group(4))
            if abs(lat) > 1000.0:   # degE7
                lat, lon = lat / 1e7, lon / 1e7
            listed.append((int(g.group(1)), int(g.group(2)), *(round(float(g.group(k)), 1) for k in range(6, 10)),
                           round(lat, 7), round(lon, 7), round(float(g.group(5)), 1)))
        want = wpl_rows(text)
        assert listed[1:] == want[1:] if kind == "wp" else listed == want, (kind, listed, want)


def test_an_operators_reboot_at_mavproxy_is_followed_and_never_re_engaged_by_the_daemon(world):
    """Issue 31: the SITL refused MAVProxy's `reboot` and `fence enable`; and --arm made the
    daemon arm and select GUIDED again after any reboot. Now the operator disarms and reboots
    the boat from MAVProxy: the daemon follows the reboot and waits (no arm, no GUIDED, no
    setpoint) until the operator arms and selects GUIDED, then the mission goes on."""
    mp, s, record = world(with_daemon=True)
    assert mp.expect(r"Mode GUIDED", 30.0), mp.text             # the daemon armed and engaged, once
    time.sleep(2.0)
    mp.cmd("disarm force")
    assert mp.expect("DISARMED", 10.0), mp.text
    mark = mp.cmd("fence enable")
    assert mp.expect(r"DO_FENCE_ENABLE: ACCEPTED|FENCE_ENABLE.*ACCEPTED", 10.0, mark), mp.text[mark:]
    mark = mp.cmd("reboot")
    assert mp.expect(r"PREFLIGHT_REBOOT_SHUTDOWN: ACCEPTED", 10.0, mark), mp.text[mark:]
    assert mp.expect(r"autopilot restarted: waiting for the operator", 20.0, mark), mp.text[mark:]
    time.sleep(6.0)                                             # 30 s simulated at speedup 5: left alone
    mp.cmd("arm throttle")
    assert mp.expect("ARMED", 10.0), mp.text
    mp.cmd("mode GUIDED")
    time.sleep(4.0)
    rec = stop_and_read(s, record)
    ap_said = rec["autopilot_said"]
    t_off = next(t for t, text in ap_said if text == "Disarmed")
    t_armed = [t for t, text in ap_said if text == "Armed" and t > t_off]
    t_guided = [t for t, m in rec["modes"] if m == "GUIDED" and t > t_off]
    assert len(t_armed) == 1 and len(t_guided) == 1, (ap_said, rec["modes"])   # the operator's, once each
    times = rec["guided_setpoint_times_s"]
    assert not [t for t in times if t_off + 1.0 < t < t_guided[0]], times
    assert any(t > t_guided[0] for t in times)                  # the mission resumed


def test_mavproxy_as_the_router_shows_the_daemons_words_with_watch_statustext(tmp_path):
    """Issue 30: with SITL -> MAVProxy (--out) -> daemon, MAVProxy showed only the autopilot's
    texts, never the daemon's ("head-on with ..."). The daemon is not at fault: MAVProxy
    forwards what its outputs send to the autopilot and displays only what its master sends,
    and an autopilot routes a broadcast STATUSTEXT to its other links, never back down the
    one it came on (ArduPilot's MAVLink_routing.cpp; the SITL does the same). MAVProxy's
    `watch STATUSTEXT` prints what its outputs send too: the operator's recipe
    (docs/daemon.md), and this is the test of it -- with a head-on ferry, MAVProxy prints the
    daemon's "head-on with 257000001" and she is steered (GUIDED)."""
    scenario = tmp_path / "short.toml"
    scenario.write_text(SHORT_RUN)
    p_mav, p_daemon = free_port(), free_port()
    procs = [daemon(tmp_path, [p_daemon], scenario)]
    try:
        mp = MavProxy(p_mav, tmp_path / "mavproxy.log", "--out", f"udpout:127.0.0.1:{p_daemon}")
        procs.append(mp)
        procs.append(sitl(tmp_path, scenario, [p_mav], speedup=5.0))
        assert mp.expect(r"online system 1|Detected vehicle 1:1", 30.0), mp.text
        mark = mp.cmd("watch STATUSTEXT")
        assert mp.expect(r"Mode GUIDED", 60.0), mp.text[-3000:]
        found = mp.expect(r"> STATUSTEXT \{[^}]*text : (head-on with 257000001[^,]*)", 120.0, mark)
        assert found, mp.text[-3000:]
        assert found.group(1).startswith("head-on with 257000001: alter to starboard")
    finally:
        for p in reversed(procs):
            p.stop()
