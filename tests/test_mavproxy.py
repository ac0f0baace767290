"""MAVProxy, the ArduPilot ground station, against the SITL and the daemon (127.0.0.1 only).

Each test types into MAVProxy as an operator would and checks what the vehicle did."""

import json
import time

import pytest
from e2e import LONG_RUN, MavProxy, daemon, free_port, sitl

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
        mp = MavProxy(gcs_port, tmp_path / "mavproxy.log")
        procs.append(mp)
        assert mp.expect(r"online system 1", 20.0), mp.text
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
    mark = mp.cmd("wp set 2")
    assert mp.expect(r"DO_SET_MISSION_CURRENT: ACCEPTED", 10.0, mark), mp.text[mark:]
    time.sleep(1.5)                                                 # 15 s simulated: she has stopped at home
    rec = stop_and_read(s, record)
    track = rec["vessels"][0]["track"]
    d_point = min(((r[1] - 100.0) ** 2 + (r[2] + 800.0) ** 2) ** 0.5 for r in track)
    last = track[-1]
    assert d_point <= 3.0, d_point                                   # WP_RADIUS 2 m, sampled at 2 Hz
    assert ((last[1] - 0.0) ** 2 + (last[2] + 900.0) ** 2) ** 0.5 <= 3.0 and last[4] < 0.1
