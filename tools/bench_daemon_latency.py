#!/usr/bin/env python3
"""Benchmark: position-in to setpoint-out latency of the guidance daemon over UDP.

A fake autopilot on 127.0.0.1 sends HEARTBEAT (1 Hz), GLOBAL_POSITION_INT at
``--rate-hz`` (10) and AIS_VESSEL reports for ``--tracks`` (200) vessels spread
over the chart (each every 2-10 s, as class A does); the daemon runs in its own
process with ``--rate-hz`` equal to the position rate. The latency of a position
is the wall time from sending it to receiving the first SET_POSITION_TARGET_GLOBAL_INT
whose time stamp is not older than it. Prints p50, p90, p99 and max.

    python tools/bench_daemon_latency.py [--seconds 30] [--tracks 200] [--rate-hz 10]

Target: p99 <= 5 ms inside the daemon at 10 Hz with 200 tracks (the daemon logs its own
receive-to-send figures when it stops; the on-the-wire figure adds this process's UDP and
Python on the same two cores).
"""

from __future__ import annotations

import argparse
import math
import random
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from usv_guidance.link.mav import MODE_GUIDED, encoder, mavlink
from usv_guidance.geo import LocalFrame

MISSION = """
name = "latency"
safe_distance_m = 50.0
[grid]
cell_size_m = 10.0
width = 300
height = 300
origin_m = [-1500.0, -1500.0]
geo_origin = [59.9, 10.7]
[[vessel]]
name = "USV"
start_m = [0.0, -1200.0]
goal_m = [0.0, 1400.0]
speed_mps = 3.0
guidance = "mavlink"
"""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="position-in to setpoint-out latency of the daemon")
    ap.add_argument("--seconds", type=float, default=30.0, help="how long to measure (default 30)")
    ap.add_argument("--tracks", type=int, default=200, help="AIS vessels (default 200)")
    ap.add_argument("--rate-hz", type=float, default=10.0, help="position and control rate (default 10)")
    args = ap.parse_args(argv)

    tmp = Path(tempfile.mkdtemp())
    (tmp / "m.toml").write_text(MISSION)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    daemon = subprocess.Popen([sys.executable, "-m", "usv_guidance.cli", "run", "--connect", f"udpin:127.0.0.1:{port}",
                               "--mission", str(tmp / "m.toml"), "--rate-hz", str(args.rate_hz)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setblocking(False)
    dest = ("127.0.0.1", port)
    mav = encoder(1, 1)
    parser = encoder(0, 0)
    frame = LocalFrame(59.9, 10.7)
    rng = random.Random(7)
    ships = [[rng.uniform(-1400, 1400), rng.uniform(-1400, 1400), rng.uniform(0, 360), rng.uniform(1, 6),
              rng.uniform(0, 2)] for _ in range(args.tracks)]
    base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink.MAV_MODE_FLAG_SAFETY_ARMED
    arrivals: list[tuple[float, bytes]] = []
    listening = threading.Event()
    listening.set()

    def receive() -> None:  # its own thread: arrival times do not wait for the sending loop
        rsock = sock.dup()
        rsock.settimeout(0.05)
        while listening.is_set():
            try:
                data, _ = rsock.recvfrom(65535)
            except (TimeoutError, socket.timeout, BlockingIOError):
                continue
            except OSError:
                break
            arrivals.append((time.monotonic(), data))
        rsock.close()

    receiver = threading.Thread(target=receive, daemon=True)
    receiver.start()
    t0 = time.monotonic()
    next_beat = next_pos = 0.0
    pending: list[tuple[int, float]] = []   # (time_boot_ms of the position, wall time sent)
    lat_ms = []
    boat_n = -1200.0
    try:
        while True:
            now = time.monotonic() - t0
            if now > args.seconds + 3.0:
                break
            if now >= next_beat:
                next_beat += 1.0
                sock.sendto(mav.heartbeat_encode(mavlink.MAV_TYPE_SURFACE_BOAT, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
                                                 base, MODE_GUIDED, mavlink.MAV_STATE_ACTIVE).pack(mav), dest)
            if now >= next_pos:
                next_pos += 1.0 / args.rate_hz
                boat_n += 3.0 / args.rate_hz
                lat, lon = frame.enu2geodetic(0.0, boat_n)
                ms = int(now * 1000)
                sock.sendto(mav.global_position_int_encode(ms, int(lat * 1e7), int(lon * 1e7), 0, 0, 300, 0, 0, 0)
                            .pack(mav), dest)
                if now > 3.0:  # after start-up
                    pending.append((ms, time.monotonic()))
            for s in ships:
                if now >= s[4]:
                    s[4] = now + rng.uniform(2, 10)
                    e = s[0] + s[3] * now * math.sin(math.radians(s[2]))
                    n = s[1] + s[3] * now * math.cos(math.radians(s[2]))
                    lat, lon = frame.enu2geodetic(e, n)
                    sock.sendto(mav.ais_vessel_encode(
                        257100000 + ships.index(s), int(lat * 1e7), int(lon * 1e7), int(s[2] * 100), int(s[2] * 100),
                        int(s[3] * 100), 0, 0, 70, 20, 10, 3, 3, b"", b"S", 0,
                        mavlink.AIS_FLAGS_VALID_COG | mavlink.AIS_FLAGS_VALID_VELOCITY).pack(mav), dest)
            time.sleep(0.0005)
    finally:
        listening.clear()
        receiver.join(1)
        daemon.send_signal(15)  # SIGTERM: the daemon logs its own view of the latency as it stops
        _, err = daemon.communicate(timeout=10)
        sock.close()
    for recv_wall, data in arrivals:
        for m in parser.parse_buffer(data) or []:
            if m.get_type() != "SET_POSITION_TARGET_GLOBAL_INT":
                continue
            while pending and pending[0][0] <= m.time_boot_ms:
                ms, sent = pending.pop(0)
                if recv_wall >= sent:
                    lat_ms.append((recv_wall - sent) * 1000.0)
    if not lat_ms:
        print("no setpoints received: is the daemon running?")
        return 1
    a = np.array(lat_ms)
    print(f"daemon latency, position in -> setpoint out, {args.rate_hz:g} Hz, {args.tracks} AIS tracks, "
          f"{len(a)} positions")
    print(f"  p50 {np.percentile(a, 50):.2f} ms   p90 {np.percentile(a, 90):.2f} ms   "
          f"p99 {np.percentile(a, 99):.2f} ms   max {a.max():.2f} ms")
    inside = [line.split(": ", 1)[-1] for line in err.splitlines() if "position-to-setpoint" in line]
    if not inside:
        print("  the daemon did not report its own latency")
        return 1
    print(f"  inside the daemon process (receive -> send): {inside[-1]}")
    p99_inside = float(inside[-1].split("p99 ")[1].split(" ms")[0])
    verdict = "meets" if p99_inside <= 5.0 else "misses"
    print(f"target: p99 <= 5 ms inside the daemon -> {p99_inside:.2f} ms ({verdict}); "
          f"on the wire {np.percentile(a, 99):.2f} ms")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
