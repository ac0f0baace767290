"""Processes and a ground station for the end-to-end tests (127.0.0.1 only)."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from usv_guidance.link.mav import mavlink, mavutil
from usv_guidance.demo import free_udp_port as free_port  # noqa: F401  (the tests import it from here)

# a short passage with a head-on ferry (the fault and lockstep tests), and the boat alone
SHORT_RUN = """
name = "short-run"
safe_distance_m = 50.0
collision_distance_m = 10.0
[grid]
cell_size_m = 10.0
width = 120
height = 120
origin_m = [-600.0, -600.0]
geo_origin = [59.9, 10.7]
[[vessel]]
name = "USV"
start_m = [0.0, -450.0]
goal_m = [0.0, 450.0]
speed_mps = 3.0
guidance = "mavlink"
max_turn_rate_deg_s = 20.0
max_accel_mps2 = 0.5
[[vessel]]
name = "ferry"
start_m = [10.0, 500.0]
heading_deg = 180.0
speed_mps = 4.0
guidance = "straight"
mmsi = 257000001
"""
ALONE = SHORT_RUN.split('[[vessel]]\nname = "ferry"')[0]   # the boat on her own

LONG_RUN = """
name = "long-run"
safe_distance_m = 50.0
collision_distance_m = 10.0
[grid]
cell_size_m = 10.0
width = 200
height = 200
origin_m = [-1000.0, -1000.0]
geo_origin = [59.9, 10.7]
[[vessel]]
name = "USV"
start_m = [0.0, -900.0]
waypoints_m = [[0.0, 0.0]]
goal_m = [0.0, 900.0]
speed_mps = 3.0
guidance = "mavlink"
max_turn_rate_deg_s = 20.0
max_accel_mps2 = 0.5
"""


class Proc:
    def __init__(self, args: list[str], log: Path) -> None:
        self.log_path = log
        self._log = open(log, "w")
        self.p = subprocess.Popen([sys.executable, *args], stdout=self._log, stderr=subprocess.STDOUT,
                                  env={**os.environ, "PYTHONUNBUFFERED": "1"})

    def alive(self) -> bool:
        return self.p.poll() is None

    def stop(self) -> int:
        """SIGTERM, as systemd stops a service (a SIGINT would be ignored by a process the
        test runner's shell started in the background); killed if not gone in 10 s."""
        if self.p.poll() is None:
            self.p.send_signal(signal.SIGTERM)
            try:
                self.p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.p.kill()
                self.p.wait()
        self._log.close()
        return self.p.returncode

    def output(self) -> str:
        if not self._log.closed:
            self._log.flush()
        return self.log_path.read_text()


def sitl(tmp: Path, scenario: Path, outs: list[int], speedup: float = 10.0, record: Path | None = None,
         extra: tuple[str, ...] = ()) -> Proc:
    args = ["-m", "sitl_bridge.cli", "--scenario", str(scenario), "--speedup", str(speedup), "-v", *extra]
    if "--signing-key" not in extra:    # an open link unless the test gives a key (the default signs)
        args.append("--no-signing")
    for port in outs:
        args += ["--out", f"udpout:127.0.0.1:{port}"]
    if record:
        args += ["--record", str(record)]
    return Proc(args, tmp / f"sitl-{outs[0]}.log")


# how long a daemon may take to say "listening on": its first start on a fresh clone compiles the
# planner's kernels (23 s idle here, 86 s with both cores busy); an event wait, so passing costs nothing
DAEMON_READY_S = 600.0


def daemon(tmp: Path, ports: list[int], mission: Path | None = None, *extra: str) -> Proc:
    """The daemon, returned once it listens (or has exited). A SITL started before that runs
    its scenario without a companion: at 20x real time a cold compile let the head-on ferry
    sail 452 s of its passage through the boat lying idle at her start."""
    args = ["-m", "usv_guidance.cli", *(["-vv"] if os.environ.get("E2E_DAEMON_DEBUG") else []), "run", "--arm"]
    for port in ports:
        args += ["--connect", f"udpin:127.0.0.1:{port}"]
    if mission:
        args += ["--mission", str(mission)]
    proc = Proc([*args, *extra], tmp / f"daemon-{ports[0]}.log")
    deadline = time.monotonic() + DAEMON_READY_S
    while proc.alive() and "listening on" not in proc.output():
        assert time.monotonic() < deadline, f"the daemon did not listen within {DAEMON_READY_S:.0f} s: {proc.output()[-2000:]}"
        time.sleep(0.05)
    return proc


class Gcs:
    """A ground station on the SITL's stream: collects messages, knows the simulated time."""

    def __init__(self, port: int) -> None:
        self.conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255, source_component=190)
        self.t_s = 0.0
        self.texts: list[tuple[float, int, str]] = []
        self.speed_mps = 0.0
        self.position_count = 0
        self.armed, self.mode = False, None          # the autopilot's, from its heartbeats
        self.lat_e7 = self.lon_e7 = 0                # the boat's last GLOBAL_POSITION_INT

    def pump(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            m = self.conn.recv_match(blocking=True, timeout=0.05)
            if m is None:
                continue
            kind = m.get_type()
            if hasattr(m, "time_boot_ms") and m.get_srcComponent() == 1:
                self.t_s = max(self.t_s, m.time_boot_ms / 1000.0)
            if kind == "STATUSTEXT":
                self.texts.append((self.t_s, m.get_srcComponent(), m.text))
            elif kind == "VFR_HUD":
                self.speed_mps = m.groundspeed
            elif kind == "GLOBAL_POSITION_INT":
                self.position_count += 1
                if m.get_srcComponent() == 1:
                    self.lat_e7, self.lon_e7 = m.lat, m.lon
            elif kind == "HEARTBEAT" and m.get_srcSystem() == 1 and m.get_srcComponent() == 1:
                self.armed = bool(m.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
                self.mode = m.custom_mode

    def wait_for(self, predicate, timeout_s: float) -> bool:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            self.pump(0.1)
            if predicate():
                return True
        return False

    def said(self, prefix: str, since_s: float = -1.0):
        return next((t for t, _, text in self.texts if text.startswith(prefix) and t >= since_s), None)

    def take(self, mode: int, arm: bool = True) -> None:
        """The operator: arm (unless ``arm`` is False) and select ``mode``, as MAVProxy's
        ``arm throttle`` and ``mode`` do."""
        if arm:
            self.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        self.command(mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, mode)

    def command(self, cmd: int, *params: float) -> None:
        p = list(params) + [0.0] * (7 - len(params))
        self.conn.mav.command_long_send(1, 1, cmd, 0, *p)

    def upload(self, mission_type: int, rows, timeout_s: float = 20.0) -> int:
        """Upload items ``(command, frame, p1, p2, p3, p4, lat, lon, alt)`` of a mission type as
        a ground station does (MISSION_COUNT, then each item asked for); the MISSION_ACK's result."""
        self.conn.mav.mission_count_send(1, 1, len(rows), mission_type)
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            m = self.conn.recv_match(type=["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], blocking=True,
                                     timeout=0.5)
            if m is None or getattr(m, "mission_type", 0) != mission_type or m.target_system != 255:
                continue
            if m.get_type() == "MISSION_ACK":
                return m.type
            cmd, frame, p1, p2, p3, p4, lat, lon, alt = rows[m.seq]
            x, y = (int(round(v * 1e7)) if math.isfinite(v) else 0 for v in (lat, lon))   # a command with no place
            self.conn.mav.mission_item_int_send(1, 1, m.seq, frame, cmd, 0, 1, p1, p2, p3, p4, x, y, alt, mission_type)
        raise TimeoutError(f"no MISSION_ACK for the upload of mission type {mission_type}")

    def close(self) -> None:
        self.conn.close()


def plan_rows(mission) -> dict[int, list]:
    """A mission (``mission.Mission``) as the items a ground station uploads: the mission (home
    first), the fence (polygon vertices with their count, circles with their radius) and the rally
    points, by MAVLink mission type."""
    from usv_guidance.mission import commands as C

    A = mavlink
    home = mission.home or (0.0, 0.0, 0.0)
    rows = [(C.NAV_WAYPOINT, A.MAV_FRAME_GLOBAL, 0, 0, 0, 0, home[0], home[1], home[2])]
    rows += [(it.command, it.frame, *it.params, it.lat_deg, it.lon_deg, it.alt_m) for it in mission.items]
    f = mission.fences
    fence = []
    for cmd, group in ((C.FENCE_POLYGON_VERTEX_INCLUSION, f.inclusion_polygons),
                       (C.FENCE_POLYGON_VERTEX_EXCLUSION, f.exclusion_polygons)):
        for poly in group:
            fence += [(cmd, A.MAV_FRAME_GLOBAL, len(poly), 0, 0, 0, lat, lon, 0.0) for lat, lon in poly]
    for cmd, group in ((C.FENCE_CIRCLE_INCLUSION, f.inclusion_circles), (C.FENCE_CIRCLE_EXCLUSION, f.exclusion_circles)):
        fence += [(cmd, A.MAV_FRAME_GLOBAL, c.radius_m, 0, 0, 0, c.lat_deg, c.lon_deg, 0.0) for c in group]
    rally = [(C.RALLY_POINT, A.MAV_FRAME_GLOBAL_RELATIVE_ALT, 0, 0, 0, 0, lat, lon, alt) for lat, lon, alt in mission.rally]
    return {A.MAV_MISSION_TYPE_MISSION: rows, A.MAV_MISSION_TYPE_FENCE: fence, A.MAV_MISSION_TYPE_RALLY: rally}


def set_position_stream(gcs: Gcs, on: bool) -> None:
    gcs.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 0 if on else -1)


class MavProxy:
    """MAVProxy (the ArduPilot ground station) driven as an operator would type into it."""

    def __init__(self, master_port: int, log: Path, *extra: str) -> None:
        import re
        import shutil
        import threading

        self._re = re
        exe = shutil.which("mavproxy.py", path=str(Path(sys.executable).parent)) or shutil.which("mavproxy.py")
        if exe is None:
            raise RuntimeError("mavproxy.py is not installed (pip install -e '.[test]')")
        self.log_path = log
        self.p = subprocess.Popen([sys.executable, exe, f"--master=udpin:127.0.0.1:{master_port}", "--nowait",
                                   "--state-basedir", str(log.parent), *extra],
                                  stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                  cwd=log.parent, env={**os.environ, "PYTHONUNBUFFERED": "1"})
        self.text = ""
        self._lock = threading.Lock()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.p.stdout:
            with self._lock:
                self.text += line

    def cmd(self, line: str) -> int:
        """Type a command; returns the output position before it (for ``expect``)."""
        with self._lock:
            mark = len(self.text)
        self.p.stdin.write(line + "\n")
        self.p.stdin.flush()
        return mark

    def expect(self, pattern: str, timeout_s: float, since: int = 0):
        """The first match of ``pattern`` in the output after ``since``, waiting up to ``timeout_s``."""
        end = time.monotonic() + timeout_s
        while True:
            with self._lock:
                found = self._re.search(pattern, self.text[since:])
            if found or time.monotonic() > end:
                return found
            time.sleep(0.05)

    def stop(self) -> None:
        """``exit`` as an operator types it; MAVProxy's threads often keep it up for seconds
        more (5 s a test, measured), so after 1 s it is killed: nothing is checked after this."""
        if self.p.poll() is None:
            try:
                self.cmd("exit")
                self.p.wait(timeout=1)
            except (OSError, subprocess.TimeoutExpired):
                self.p.kill()
                self.p.wait()
        log = self.log_path
        log.write_text(self.text)
