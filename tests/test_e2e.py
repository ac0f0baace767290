"""End to end: the SITL and the daemon as separate processes over UDP on 127.0.0.1."""

import collections
import json
import random
import re
import socket
import subprocess
import sys
import threading
from pathlib import Path

import pytest
from e2e import LONG_RUN, Gcs, daemon, free_port, set_position_stream, sitl

from usv_guidance.link.mav import encoder
from usv_guidance.demo import demo_scenario_path, run_demo

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture
def long_run(tmp_path):
    path = tmp_path / "long.toml"
    path.write_text(LONG_RUN)
    return path


def test_demo_mission_with_a_crossing_and_a_head_on_ship(tmp_path):
    s = run_demo(tmp_path / "demo", speedup=40.0, echo=lambda *_: None, lockstep=True)   # lock-stepped: x40 is safe
    assert s["ended_because"] == "mission complete", s
    assert s["arrived"] and not s["grounded"]
    assert {ship["name"] for ship in s["ships"]} == {"ferry", "cargo"}
    for ship in s["ships"]:  # never under the safe distance, from the SITL's true tracks
        assert ship["min_separation_m"] >= s["safe_distance_m"], ship
    said = [e["text"] for e in s["encounters"]]
    assert any(t.startswith("head-on with 257000001: alter to starboard; starboard") for t in said), said
    assert any(t.startswith("crossing-give-way with 257000002: alter to starboard") for t in said), said
    assert (tmp_path / "demo" / "demo.png").stat().st_size > 10_000
    # issue 31: the demo controls both ends, so it signs (a fresh key, its owner's alone), and
    # every frame the daemon took was signed with it
    key = tmp_path / "demo" / "demo.key"
    assert key.stat().st_mode & 0o077 == 0 and len(key.read_text().strip()) == 32   # a passphrase, as MAVProxy takes
    daemon_log = (tmp_path / "demo" / "daemon.log").read_text()
    assert "unauthenticated" not in daemon_log and "unsigned-or-bad-signature" not in daemon_log, daemon_log[-2000:]
    tlog = (tmp_path / "demo" / "demo.tlog").read_bytes()
    assert len(tlog) > 10_000
    from usv_guidance.link.mav import mavutil

    path = tmp_path / "demo" / "demo.tlog"
    replay = mavutil.mavlink_connection(str(path))
    kinds, from_daemon = set(), collections.Counter()
    while (m := replay.recv_match()) is not None:
        kinds.add(m.get_type())
        if m.get_srcComponent() == mavutil.mavlink.MAV_COMP_ID_ONBOARD_COMPUTER:
            from_daemon[m.get_type()] += 1
    assert {"HEARTBEAT", "GLOBAL_POSITION_INT", "AIS_VESSEL", "STATUSTEXT", "MISSION_ITEM_INT"} <= kinds
    # what the daemon sent is in the ground station's log: its heartbeats, setpoints and words
    assert from_daemon["SET_POSITION_TARGET_GLOBAL_INT"] > 100 and from_daemon["STATUSTEXT"] >= 3, from_daemon
    # pymavlink's own tools read it: no sender has a gap in its sequence, and the mission is there
    tools = Path(sys.executable).parent
    loss = subprocess.run([sys.executable, str(tools / "mavloss.py"), str(path)], capture_output=True, text=True)
    assert re.search(r"Total: \d+ packets, 0 lost 0\.0%", loss.stdout), loss.stdout + loss.stderr
    out = tmp_path / "mission.txt"
    got = subprocess.run([sys.executable, str(tools / "mavmission.py"), "--output", str(out), str(path)],
                         capture_output=True, text=True)
    assert "Saved 5 waypoints" in got.stdout, got.stdout + got.stderr
    assert len(out.read_text().splitlines()) == 6    # the header, home and the 4 items the SITL holds
    assert demo_scenario_path().exists()


def start(tmp_path, scenario, *, two_links=False):
    p_d, p_b, p_g = free_port(), free_port(), free_port()
    ports = [p_d, p_b] if two_links else [p_d]
    gcs = Gcs(p_g)
    d = daemon(tmp_path, ports, scenario)
    s = sitl(tmp_path, scenario, [*ports, p_g], speedup=10.0)
    return gcs, d, s, ports


def test_failsafe_stops_within_3_s_and_resumes(tmp_path, long_run):
    gcs, d, s, _ = start(tmp_path, long_run)
    try:
        assert gcs.wait_for(lambda: gcs.speed_mps > 2.5, 20), d.output()
        t_cut = gcs.t_s
        set_position_stream(gcs, False)
        assert gcs.wait_for(lambda: gcs.said("failsafe: no position", t_cut) is not None, 10), gcs.texts
        t_stop = gcs.said("failsafe: no position", t_cut)
        assert t_stop - t_cut <= 3.0 + 0.5 + 0.5   # 3 s, one control period, and the GCS's view of the clock
        assert gcs.wait_for(lambda: gcs.speed_mps < 0.05, 5)   # the boat really stopped
        set_position_stream(gcs, True)
        assert gcs.wait_for(lambda: gcs.said("position back: resuming", t_cut) is not None, 10)
        assert gcs.wait_for(lambda: gcs.speed_mps > 2.0, 10)
        assert d.alive() and s.alive()
    finally:
        s.stop(), d.stop(), gcs.close()


class Relay(threading.Thread):
    """A UDP link that can be cut: SITL <-> relay port <-> daemon port."""

    def __init__(self, listen_port: int, daemon_port: int) -> None:
        super().__init__(daemon=True)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", listen_port))
        self.sock.settimeout(0.05)
        self.daemon_addr = ("127.0.0.1", daemon_port)
        self.sitl_addr = None
        self.cut = False
        self.running = True

    def run(self) -> None:
        while self.running:
            try:
                data, addr = self.sock.recvfrom(65535)
            except socket.timeout:
                continue
            except OSError:
                continue
            if self.cut:
                continue
            if addr == self.daemon_addr:
                if self.sitl_addr:
                    self.sock.sendto(data, self.sitl_addr)
            else:
                self.sitl_addr = addr
                self.sock.sendto(data, self.daemon_addr)

    def stop(self) -> None:
        self.running = False
        self.join(1)
        self.sock.close()


def test_failover_to_the_backup_link_within_3_s(tmp_path, long_run):
    p_primary, p_backup, p_relay, p_g = free_port(), free_port(), free_port(), free_port()
    relay = Relay(p_relay, p_primary)
    relay.start()
    gcs = Gcs(p_g)
    d = daemon(tmp_path, [p_primary, p_backup], long_run)
    s = sitl(tmp_path, long_run, [p_relay, p_backup, p_g], speedup=10.0)
    try:
        assert gcs.wait_for(lambda: gcs.speed_mps > 2.5, 20), d.output()
        t_cut = gcs.t_s
        relay.cut = True
        assert gcs.wait_for(lambda: gcs.said("link: switched to backup", t_cut) is not None, 10), gcs.texts
        assert gcs.said("link: switched to backup", t_cut) - t_cut <= 3.0
        gcs.pump(2.0)  # 20 s simulated on the backup alone
        assert gcs.said("guided: no setpoint") is None     # setpoints never stopped
        assert gcs.speed_mps > 2.5
        relay.cut = False
        t_back = gcs.t_s
        assert gcs.wait_for(lambda: gcs.said("link: switched to primary", t_back) is not None, 10)
    finally:
        s.stop(), d.stop(), gcs.close(), relay.stop()


def fuzz_datagrams(rng: random.Random):
    mav = encoder(1, 1)  # even frames that claim to be the autopilot's
    good = [mav.heartbeat_encode(11, 3, 0, 0, 0), mav.global_position_int_encode(0, 0, 0, 0, 0, 0, 0, 0, 0),
            mav.ais_vessel_encode(1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, b"", b"", 0, 0)]
    while True:
        kind = rng.randrange(4)
        if kind == 0:
            yield bytes(rng.randrange(256) for _ in range(rng.randrange(1, 300)))
        elif kind == 1:
            frame = rng.choice(good).pack(mav)
            yield frame[: rng.randrange(1, len(frame))]
        elif kind == 2:
            frame = bytearray(rng.choice(good).pack(mav))
            for _ in range(rng.randrange(1, 5)):
                frame[rng.randrange(len(frame))] = rng.randrange(256)
            yield bytes(frame)
        else:
            lat = rng.randrange(-900000000, 900000000)
            yield mav.global_position_int_encode(rng.randrange(2**32), lat, rng.randrange(-1800000000, 1800000000), 0, 0,
                                                 rng.randrange(-3000, 3000), rng.randrange(-3000, 3000), 0,
                                                 rng.randrange(65536)).pack(mav)


def test_fuzzed_socket_keeps_steering(tmp_path, long_run):
    gcs, d, s, ports = start(tmp_path, long_run)
    rng = random.Random(1234)
    try:
        assert gcs.wait_for(lambda: gcs.speed_mps > 2.5, 20), d.output()
        fuzzer = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sent = 0
        end_t = gcs.t_s + 30.0
        for datagram in fuzz_datagrams(rng):
            fuzzer.sendto(datagram, ("127.0.0.1", ports[0]))
            sent += 1
            if sent % 50 == 0:
                gcs.pump(0.02)
                if gcs.t_s >= end_t:
                    break
        fuzzer.close()
        assert sent > 1000
        assert d.alive()
        gcs.pump(1.0)
        assert gcs.said("guided: no setpoint") is None   # it kept steering all along
        assert gcs.speed_mps > 2.5
    finally:
        s.stop(), d.stop(), gcs.close()


def test_traffic_only_as_nmea_over_udp_is_avoided_as_with_ais_vessel(tmp_path):
    s = run_demo(tmp_path / "nmea", speedup=40.0, echo=lambda *_: None, ais_nmea=True, lockstep=True)
    assert s["ended_because"] == "mission complete" and s["arrived"]
    for ship in s["ships"]:
        assert ship["min_separation_m"] >= s["safe_distance_m"], ship
    said = [e["text"] for e in s["encounters"]]
    assert any(t.startswith("head-on with 257000001: alter to starboard; starboard") for t in said), said
    assert any(t.startswith("crossing-give-way with 257000002") for t in said)
    log = (tmp_path / "nmea" / "daemon.log").read_text()
    assert "NMEA:updated" in log and "AIS_VESSEL:" not in log   # the tracks came from NMEA alone


def test_a_ship_without_ais_seen_only_by_radar_is_avoided_beyond_the_safe_distance(tmp_path):
    """mission_files/sitl_radar.toml (docs/daemon.md): a fishing boat with no AIS meets the boat
    head-on, a ferry with AIS crosses ahead. The SITL's radar sends both as ARPA targets ($RATTM
    over UDP, ``--radar-out``) to the daemon's ``--radar``. Without the radar the fishing boat
    came within 10 m of her (the same run, measured: nothing told the daemon of her); with it
    the head-on is declared with the radar's target and kept beyond the safe distance, and the
    ferry, seen by both, is one target under her MMSI."""
    scenario = ROOT / "mission_files" / "sitl_radar.toml"
    s = run_demo(tmp_path / "radar", speedup=40.0, scenario=scenario, echo=lambda *_: None, lockstep=True,
                 radar=True, plot=False)
    assert s["ended_because"] == "mission complete" and s["arrived"]
    fishing = next(x for x in s["ships"] if x["name"] == "fishing boat")
    assert fishing["mmsi"] is None and fishing["min_separation_m"] >= s["safe_distance_m"], fishing
    said = [e["text"] for e in s["encounters"]]
    assert any(t.startswith("head-on with radar:1: alter to starboard") for t in said), said
    assert not any("radar:2" in t for t in said), said     # the ferry (the radar's target 2) is named by her MMSI
    log = (tmp_path / "radar" / "daemon.log").read_text()
    assert re.search(r"radar NMEA: decoded \{'TTM': \d+\}, dropped none; 1 radar target paired with AIS", log), log[-3000:]
    # the demo's recording of the daemon's view: every channel, in time order, the radar's target in it
    from test_view import read_mcap

    msgs = read_mcap(tmp_path / "radar" / "demo.mcap")
    schemas = {t: sch for t, sch, _, _ in msgs}
    assert schemas["/own/fix"] == "foxglove.LocationFix" and schemas["/log"] == "foxglove.Log"
    assert schemas["/mission"] == schemas["/chart"] == schemas["/tracks/map"] == "foxglove.GeoJSON"
    assert {"/tracks", "/decision", "/encounters"} <= set(schemas)
    times = [t for _, _, t, _ in msgs]
    assert times == sorted(times)
    sources = {tr["id"]: tr["sources"] for t, _, _, d in msgs if t == "/tracks" for tr in json.loads(d)["tracks"]}
    assert sources["radar:1"] == ["radar"] and sources["257000021"] == ["ais", "radar"], sources
    last = [json.loads(d)["tracks"] for t, _, _, d in msgs if t == "/tracks"][-1]
    assert all(tr["ellipse"]["semi_major_m"] >= tr["ellipse"]["semi_minor_m"] > 0 for tr in last), last
    local = [json.loads(d) for t, _, _, d in msgs if t == "/decision" and json.loads(d)["mode"] == "local"]
    assert local and local[0]["candidates"] and local[0]["rule"]
    assert any(b"head-on with radar:1" in d for t, _, _, d in msgs if t == "/log")


def test_a_live_daemon_serves_its_view_to_a_websocket_client(tmp_path, long_run):
    """``run --foxglove 127.0.0.1:0``: the daemon says where its view is, and a client that
    subscribes to the own ship's fix gets LocationFix frames while she sails."""
    from websockets.sync.client import connect

    p_d, p_g = free_port(), free_port()
    gcs = Gcs(p_g)
    d = daemon(tmp_path, [p_d], long_run, "--foxglove", "127.0.0.1:0")
    s = sitl(tmp_path, long_run, [p_d, p_g], speedup=5.0)
    try:
        m = re.search(r"Foxglove live view on ws://127\.0\.0\.1:(\d+)", d.output())
        assert m, d.output()[-2000:]
        with connect(f"ws://127.0.0.1:{m.group(1)}", subprotocols=["foxglove.sdk.v1"], open_timeout=60) as ws:
            channels = {}
            while "/own/fix" not in channels:
                msg = json.loads(ws.recv(timeout=60))
                if msg["op"] == "advertise":
                    channels.update({c["topic"]: c for c in msg["channels"]})
            assert channels["/own/fix"]["schemaName"] == "foxglove.LocationFix"
            ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": channels["/own/fix"]["id"]}]}))
            got = 0
            while got < 3:                     # she sails: fixes keep coming
                frame = ws.recv(timeout=60)
                if isinstance(frame, bytes) and frame[0] == 1:
                    got += 1
        assert gcs.wait_for(lambda: gcs.speed_mps > 2.5, 60), d.output()[-2000:]
    finally:
        s.stop(), d.stop(), gcs.close()


def test_fuzzed_nmea_source_keeps_the_daemon_steering(tmp_path, long_run):
    from pyais import encode_dict

    p_d, p_g, p_ais = free_port(), free_port(), free_port()
    gcs = Gcs(p_g)
    d = daemon(tmp_path, [p_d], long_run, "--ais", f"udp://127.0.0.1:{p_ais}")
    s = sitl(tmp_path, long_run, [p_d, p_g], speedup=10.0)
    rng = random.Random(99)
    good = encode_dict({"type": 1, "mmsi": 257000001, "lat": 59.9, "lon": 10.7, "speed": 5.0}, talker_id="AI",
                       sentence_type="VDM")
    good += encode_dict({"type": 5, "mmsi": 257000001, "shipname": "X"}, talker_id="AI", sentence_type="VDM",
                        seq_id=2)
    try:
        assert gcs.wait_for(lambda: gcs.speed_mps > 2.5, 20), d.output()
        fuzzer = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        end_t = gcs.t_s + 30.0
        sent = 0
        while gcs.t_s < end_t:
            if rng.random() < 0.5:
                data = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 200)))
            else:
                line = list(rng.choice(good))
                for _ in range(rng.randrange(0, 5)):
                    line[rng.randrange(len(line))] = chr(rng.randrange(32, 127))
                data = "".join(line)[: rng.randrange(1, len(line) + 1)].encode()
            fuzzer.sendto(data, ("127.0.0.1", p_ais))
            sent += 1
            if sent % 50 == 0:
                gcs.pump(0.02)
        fuzzer.close()
        assert sent > 1000 and d.alive()
        gcs.pump(1.0)
        assert gcs.said("guided: no setpoint") is None
        assert gcs.speed_mps > 2.5
    finally:
        s.stop(), d.stop(), gcs.close()
    assert "AIS NMEA dropped" in d.output()
