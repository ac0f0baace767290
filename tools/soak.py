#!/usr/bin/env python3
"""Soak: the SITL and the daemon over UDP for hours of simulated time, sampling the memory
(RSS) and CPU of both processes.

The boat shuttles between two waypoints 2 km apart (11 legs: more than two hours at
3 m/s) while twenty ships cross the chart on straight courses, so the tracker fills and
empties. Both processes run at ``--speedup`` (20): two simulated hours take six minutes.
Every ``--sample-s`` (10) wall seconds it prints the simulated time and each process's
RSS and CPU share; at the end, each one's RSS at the first and last sample and the
growth per simulated hour after the first simulated ten minutes (start-up done).

    python tools/soak.py [--hours 2] [--speedup 20] [--sample-s 10]

Expected: the daemon's RSS stays flat (it keeps no history); the SITL's grows by its
record (the boat's track at 2 Hz and every setpoint, written as JSON when it stops).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import psutil

from usv_guidance.demo import free_udp_port
from usv_guidance.link import signing

HEAD = """
name = "soak"
safe_distance_m = 50.0
collision_distance_m = 10.0
max_time_s = {max_time_s}
[grid]
cell_size_m = 10.0
width = 300
height = 300
origin_m = [-1500.0, -1500.0]
geo_origin = [59.9, 10.7]
[[vessel]]
name = "USV"
start_m = [0.0, -1000.0]
waypoints_m = {waypoints}
goal_m = [0.0, {goal_n}]
speed_mps = 3.0
guidance = "mavlink"
max_turn_rate_deg_s = 20.0
max_accel_mps2 = 0.5
"""

SHIP = """
[[vessel]]
name = "ship{k}"
start_m = [{e:.0f}, {n:.0f}]
heading_deg = {h:.0f}
speed_mps = {v:.1f}
guidance = "straight"
mmsi = {mmsi}
"""


def scenario(hours: float) -> str:
    legs = int(hours * 3600 * 3.0 / 2000.0) + 2
    ends = [[0.0, 1000.0 if k % 2 == 0 else -1000.0] for k in range(legs)]
    text = HEAD.format(max_time_s=hours * 3600.0, waypoints=ends[:-1], goal_n=ends[-1][1])
    for k in range(20):    # ships crossing east-west and west-east, spread along the shuttle
        east = -1400.0 if k % 2 == 0 else 1400.0
        text += SHIP.format(k=k, e=east, n=-900.0 + 95.0 * k, h=90.0 if k % 2 == 0 else 270.0, v=1.0 + 0.2 * (k % 5),
                            mmsi=311000000 + k)
    return text


def sample(proc: psutil.Process) -> tuple[float, float]:
    """(RSS in MB, CPU share in % of one core since the last call)."""
    with proc.oneshot():
        return proc.memory_info().rss / 1e6, proc.cpu_percent(None)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="SITL + daemon soak: RSS and CPU over simulated hours")
    ap.add_argument("--hours", type=float, default=2.0, help="simulated hours (default 2)")
    ap.add_argument("--speedup", type=float, default=20.0, help="simulated seconds per wall second (default 20)")
    ap.add_argument("--sample-s", type=float, default=10.0, help="wall seconds between samples (default 10)")
    args = ap.parse_args(argv)
    tmp = Path(tempfile.mkdtemp(prefix="soak-"))
    path = tmp / "soak.toml"
    path.write_text(scenario(args.hours))
    p_daemon = free_udp_port()
    key = tmp / "soak.key"           # signed, as the demo: both ends are ours
    signing.new_key_file(key)
    daemon = subprocess.Popen([sys.executable, "-m", "usv_guidance.cli", "run", "--arm", "--connect",
                               f"udpin:127.0.0.1:{p_daemon}", "--mission", str(path), "--signing-key", str(key)],
                              stdout=open(tmp / "daemon.log", "w"), stderr=subprocess.STDOUT)
    sitl = subprocess.Popen([sys.executable, "-m", "sitl_bridge.cli", "--scenario", str(path), "--speedup",
                             str(args.speedup), "--out", f"udpout:127.0.0.1:{p_daemon}", "--max-time-s",
                             str(args.hours * 3600.0), "--record", str(tmp / "record.json"),
                             "--signing-key", str(key)],
                            stdout=open(tmp / "sitl.log", "w"), stderr=subprocess.STDOUT)
    procs = {"daemon": psutil.Process(daemon.pid), "sitl": psutil.Process(sitl.pid)}
    for p in procs.values():
        p.cpu_percent(None)
    rows = []
    t0 = time.monotonic()
    print(f"soak: {args.hours:g} h simulated at x{args.speedup:g}; logs in {tmp}")
    print(f"{'sim t [s]':>10} {'daemon RSS [MB]':>16} {'daemon CPU [%]':>15} {'SITL RSS [MB]':>14} {'SITL CPU [%]':>13}")
    try:
        while sitl.poll() is None and daemon.poll() is None:
            time.sleep(args.sample_s)
            if sitl.poll() is not None:
                break
            t_sim = (time.monotonic() - t0) * args.speedup
            (dm, dc), (sm, sc) = sample(procs["daemon"]), sample(procs["sitl"])
            rows.append((t_sim, dm, dc, sm, sc))
            print(f"{t_sim:10.0f} {dm:16.1f} {dc:15.1f} {sm:14.1f} {sc:13.1f}", flush=True)
    finally:
        for p in (sitl, daemon):
            if p.poll() is None:
                p.send_signal(15)   # SIGTERM: both write their reports (a SIGINT may be ignored)
                try:
                    p.wait(15)
                except subprocess.TimeoutExpired:
                    p.kill()
    if len(rows) < 3:
        print("too few samples", file=sys.stderr)
        return 1
    settled = [r for r in rows if r[0] >= 600.0] or rows
    for name, col in (("daemon", 1), ("SITL", 3)):
        first, last = settled[0], settled[-1]
        hours = max((last[0] - first[0]) / 3600.0, 1e-9)
        print(f"{name}: RSS {rows[0][col]:.1f} MB at the first sample, {first[col]:.1f} MB at "
              f"{first[0]:.0f} s, {last[col]:.1f} MB at {last[0]:.0f} s: "
              f"{(last[col] - first[col]) / hours:+.1f} MB per simulated hour; max {max(r[col] for r in rows):.1f} MB; "
              f"mean CPU {sum(r[col + 1] for r in rows) / len(rows):.0f} % of one core")
    said = (tmp / "daemon.log").read_text()
    print(f"daemon: {said.count('mission complete')} 'mission complete', {said.count('Traceback')} tracebacks")
    return 0


if __name__ == "__main__":
    sys.exit(main())
