"""The Foxglove view (usv_guidance.view): what an MCAP recording holds, read back with ``mcap``,
and what a WebSocket client of the live server receives."""

from __future__ import annotations

import json
import struct
import threading
from collections import Counter
from pathlib import Path

import pytest
from mcap.reader import make_reader

from usv_guidance.cli import main
from usv_guidance.errors import UsvGuidanceError
from usv_guidance.geo import LocalFrame
from usv_guidance.grid import OccupancyGrid
from usv_guidance.guidance import Setpoint
from usv_guidance.messages import OwnShip
from usv_guidance.traffic import Traffic
from usv_guidance.view import scene
from usv_guidance.view.foxglove_sink import FoxgloveSink, parse_serve

ROOT = Path(__file__).resolve().parent.parent
SCHEMAS = {"/own/fix": "foxglove.LocationFix", "/own/pose": "foxglove.PoseInFrame", "/tracks": "usv_guidance.tracks",
           "/tracks/map": "foxglove.GeoJSON", "/encounters": "usv_guidance.encounters",
           "/decision": "usv_guidance.decision", "/mission": "foxglove.GeoJSON", "/chart": "foxglove.GeoJSON",
           "/truth": "foxglove.GeoJSON", "/log": "foxglove.Log"}


def read_mcap(path: Path):
    """[(topic, schema name, log_time, data)] in the file's order."""
    with open(path, "rb") as fh:
        return [(ch.topic, s.name if s else None, m.log_time, m.data) for s, ch, m in
                make_reader(fh).iter_messages(log_time_order=False)]


def test_simulate_mcap_holds_every_channel_with_its_schema_in_time_order(tmp_path, capsys):
    out = tmp_path / "head_on.mcap"
    assert main(["simulate", str(ROOT / "mission_files/scenarios/head_on.toml"), "--mcap", str(out)]) == 0
    steps = int(capsys.readouterr().out.split(" s simulated")[0].rsplit(" ", 1)[1])
    msgs = read_mcap(out)
    assert {t: s for t, s, _, _ in msgs} == SCHEMAS
    counts = Counter(t for t, _, _, _ in msgs)
    for topic in ("/own/fix", "/own/pose", "/tracks", "/encounters", "/decision", "/truth"):
        assert counts[topic] == counts["/own/fix"], topic
    assert counts["/own/fix"] >= steps - 1 and counts["/mission"] >= 1 and counts["/log"] >= 1
    times = [t for _, _, t, _ in msgs]
    assert times == sorted(times)
    decisions = [json.loads(d) for t, _, _, d in msgs if t == "/decision"]
    local = [d for d in decisions if d["mode"] == "local"]
    assert local, "the head-on was decided in local mode"
    assert local[0]["rule"] and local[0]["candidates"] and "waypoint" in local[0]["terms"]
    chosen = local[0]
    assert any(c["heading_deg"] == chosen["heading_deg"] and c["speed_mps"] == chosen["speed_mps"]
               for c in chosen["candidates"])
    enc = [json.loads(d) for t, _, _, d in msgs if t == "/encounters"]
    assert any(e["class"] == "head-on" for x in enc for e in x["encounters"])


def test_scene_geojson_is_valid_lat_lon_and_the_chart_covers_the_occupied_cells():
    frame = LocalFrame(59.9, 10.7)
    grid = OccupancyGrid(20, 10, 10.0, (-100.0, -50.0))
    grid.occupied[2:5, 3] = True           # one run of three cells in row 3
    grid.occupied[7, 3] = True              # and one of one
    chart = json.loads(scene.chart_geojson(frame, grid))
    (feature,) = chart["features"]
    assert feature["geometry"]["type"] == "MultiPolygon" and len(feature["geometry"]["coordinates"]) == 2
    ring = feature["geometry"]["coordinates"][0][0]
    lat, lon = frame.enu2geodetic(-100.0 + 2 * 10.0, -50.0 + 3 * 10.0)
    assert ring[0] == pytest.approx([lon, lat]) and ring[0] == ring[-1]
    mission = json.loads(scene.mission_geojson(frame, (0.0, 0.0), [(0.0, 500.0), (300.0, 800.0)]))
    legs = mission["features"][0]["geometry"]
    assert legs["type"] == "LineString" and len(legs["coordinates"]) == 3
    assert [f["properties"]["name"] for f in mission["features"][1:]] == ["waypoint 1", "waypoint 2"]


def test_tracks_payload_says_each_target_s_sources_room_and_age():
    frame = LocalFrame(59.9, 10.7)
    tr = Traffic(["257000001", "radar:3"], [100.0, -50.0], [200.0, 400.0], [90.0, 180.0], [3.0, 1.0], [30.0, 12.0],
                 [257000001, None], [8.0, 9.5])
    p = scene.tracks_payload(frame, tr, 10.0, lambda tid: ("radar",) if tid.startswith("radar") else ("ais", "radar"),
                             lambda tid: (7.5, 3.0, 90.0))
    a, b = p["tracks"]
    assert a["sources"] == ["ais", "radar"] and a["mmsi"] == 257000001 and a["age_s"] == 2.0 and a["room_m"] == 30.0
    assert b["sources"] == ["radar"] and b["mmsi"] is None and b["sigma_m"] == 7.5
    assert b["ellipse"] == {"semi_major_m": 7.5, "semi_minor_m": 3.0, "orientation_deg": 90.0}
    geo = json.loads(scene.tracks_geojson(frame, p, 50.0))
    rooms = [f for f in geo["features"] if "room_m" in f["properties"]]
    assert [f["properties"]["room_m"] for f in rooms] == [80.0, 62.0]
    # the 2-sigma ellipse of the first: 15 m east-west (its major axis points east), 6 m north-south
    ring = next(f for f in geo["features"] if f["properties"]["name"] == "257000001 2 sigma")["geometry"]["coordinates"][0]
    east, north = frame.geodetic2enu([c[1] for c in ring], [c[0] for c in ring])
    assert max(east) - 100.0 == pytest.approx(15.0, abs=0.1) and max(north) - 200.0 == pytest.approx(6.0, abs=0.1)


def test_foxglove_address_is_host_and_port_on_loopback_unless_a_host_is_given():
    assert parse_serve("8765") == ("127.0.0.1", 8765)
    assert parse_serve("0.0.0.0:9000") == ("0.0.0.0", 9000)
    with pytest.raises(UsvGuidanceError, match="--foxglove"):
        parse_serve("localhost:http")


def _one_step(sink: FoxgloveSink, k: int) -> None:
    frame = LocalFrame(59.9, 10.7)
    tr = Traffic(["257000001"], [100.0], [300.0], [180.0], [4.0], [20.0], [257000001], [0.0])
    sp = Setpoint(0.0, 3.0, "global", "to waypoint 1", 0.0, 500.0, 0)
    sink.step(1_766_620_800_000_000_000 + k * 100_000_000, 0.1 * k, frame, OwnShip(0.0, k, 0.0, 3.0, 0.1 * k),
              frame.enu2geodetic(0.0, k), tr, sp, None, 50.0)


def test_a_websocket_client_of_the_live_server_is_told_the_channels_and_gets_the_messages():
    """The Foxglove WebSocket protocol (foxglove-sdk's subprotocol foxglove.sdk.v1): the server advertises its channels,
    the client subscribes to one, and each message then comes as a binary frame: opcode 1, the
    subscription id, the log time, the payload."""
    from websockets.sync.client import connect

    sink = FoxgloveSink(serve=("127.0.0.1", 0))
    stop = threading.Event()

    def publish():
        k = 0
        while not stop.is_set():        # a live daemon: a step every 100 ms until the client has what it asked for
            _one_step(sink, k)
            k += 1
            stop.wait(0.1)

    publisher = threading.Thread(target=publish, daemon=True)
    try:
        with connect(f"ws://127.0.0.1:{sink.port}", subprotocols=["foxglove.sdk.v1"], open_timeout=30) as ws:
            channels = {}
            while "/decision" not in channels or "/own/fix" not in channels:
                msg = json.loads(ws.recv(timeout=30))
                if msg["op"] == "advertise":
                    channels.update({c["topic"]: c for c in msg["channels"]})
            assert channels["/own/fix"]["schemaName"] == "foxglove.LocationFix"
            assert {"/own/fix", "/tracks", "/decision", "/mission", "/chart", "/log"} <= set(channels)
            ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                {"id": 7, "channelId": channels["/decision"]["id"]}]}))
            publisher.start()
            while True:
                frame = ws.recv(timeout=30)
                if isinstance(frame, bytes) and frame[0] == 1:
                    break
            sub_id, log_time = struct.unpack_from("<IQ", frame, 1)
            payload = json.loads(frame[13:])
            assert sub_id == 7 and log_time >= 1_766_620_800_000_000_000
            assert payload["mode"] == "global" and payload["speed_mps"] == 3.0
    finally:
        stop.set()
        if publisher.is_alive():
            publisher.join(5)
        sink.close()


def test_the_layout_in_the_repository_is_the_tool_s_and_names_only_topics_the_view_sends():
    import importlib.util
    import re

    spec = importlib.util.spec_from_file_location("foxglove_layout", ROOT / "tools" / "foxglove_layout.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    text = (ROOT / "docs" / "foxglove_layout.json").read_text()
    assert text == tool.layout().to_json() + "\n", "run: python tools/foxglove_layout.py"
    named = set(re.findall(r'"(/[a-z/]+)(?:\.[a-z]+)?"', text))
    assert named and named <= set(scene.TOPICS), named - set(scene.TOPICS)
    assert {"/own/fix", "/tracks/map", "/mission", "/chart", "/decision", "/tracks", "/log"} <= named


def test_a_view_that_fails_is_counted_once_and_never_stops_the_daemon(caplog):
    from usv_guidance.daemon.view import DaemonView

    class Full:
        calls = 0

        def step(self, *a):
            Full.calls += 1
            raise OSError(28, "No space left on device")

        say = static = step

        def close(self):
            pass

    counters = Counter()
    view = DaemonView(Full(), counters, clock_ns=lambda: 0)
    for _ in range(5):
        view.step(0.0, None, None, None, None, None, None, 50.0, None, None)
        view.flush()
        view.say("head-on with 257000001", "notice")
    assert counters["view-error"] == 1 and Full.calls == 1
    assert "no more view this run, the boat sails on" in caplog.text
