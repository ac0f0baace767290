"""``usv-guidance demo``: the SITL and the daemon as two processes over UDP loopback.

Starts ``usv-sitl`` with the built-in harbour scenario (``data/demo_harbour.toml``:
a harbour entrance between breakwaters, a three-leg route, a ferry head-on, a
cargo ship crossing from starboard, two islets), starts ``usv-guidance run --arm``
against it with the operator's plan (``data/demo_harbour.plan``, the same route
with the breakwaters and islets as exclusion fences, kept 20 m clear), listens to the SITL's
stream as a ground station would (downloading the autopilot's mission as one does on
connecting) and writes it as a ``.tlog`` (MAVExplorer and QGroundControl replay it),
with every frame the daemon sent merged in from the daemon's own ``--tlog`` (its setpoints
and STATUSTEXTs, each sender's sequence unbroken: ``mavloss.py`` finds no loss), waits
until the daemon reports the mission complete,
stops both, and prints a summary from the SITL's true tracks: arrival, the
closest approach to each ship, and the encounters the daemon announced. Writes a
trajectory plot.
"""

from __future__ import annotations

import json
import math
import os
import signal
import socket
import subprocess
import sys
import time
from importlib import resources
from pathlib import Path

from usv_guidance.sim.metrics import step_closest_approach
from usv_guidance.errors import UsvGuidanceError
from usv_guidance.scenario import load_scenario


def demo_scenario_path() -> Path:
    return Path(str(resources.files("usv_guidance") / "data" / "demo_harbour.toml"))


# The chart demo (``demo --chart CELL``): a survey USV (draft 0.5 m + 0.5 m clearance, air draft
# 3 m) leaves Annapolis Roads -- the nearest water to the city dock that a 1:80 000 cell charts
# deeper than her safety depth: Annapolis harbour itself is one 0.0-1.8 m area on it -- crosses
# to the main channel, meeting a ferry head-on and a cargo ship coming up the channel from her
# starboard hand, and passes under the Bay Bridge's Chesapeake Channel span.
CHART_DEMO_START_DEG = (38.9661, -76.4591)
CHART_DEMO_WAYPOINT_DEG = (38.9800, -76.3820)    # in the main channel, south of the Bay Bridge
CHART_DEMO_GOAL_DEG = (38.9985, -76.3820)        # through the Chesapeake Channel span (55.4 m)
# (name, MMSI, course, speed, where on her first leg they would meet if nobody gave way, how far the
# ship sails on past it as a share of its way there: the ferry berths in Annapolis Roads)
CHART_DEMO_SHIPS = (("ferry", 257000001, 258.0, 4.0, 0.25, 0.3), ("cargo", 257000002, 2.0, 4.0, 0.75, 1.0))


def chart_demo_scenario(cell: Path, out_dir: Path) -> Path:
    """The chart demo's scenario, written into ``out_dir`` (the cell named by its absolute
    path); a cell that does not cover the passage is refused in one line."""
    from usv_guidance.charts.scenario_chart import ChartSpec
    from usv_guidance.eval.real_water import USV, meeting_track_deg
    from usv_guidance.geo import LocalFrame
    from usv_guidance.geometry import bearing_deg

    given, cell = str(cell), Path(cell).resolve()      # errors name the cell as the user gave it
    spec = ChartSpec((str(cell),), USV.draft_m, USV.ukc_m, USV.air_draft_m)
    spec.features()          # a bad cell is said here, in one line
    frame = LocalFrame(*CHART_DEMO_START_DEG)
    wp_m, goal_m = frame.geodetic2enu(*CHART_DEMO_WAYPOINT_DEG), frame.geodetic2enu(*CHART_DEMO_GOAL_DEG)
    store = spec.store(CHART_DEMO_START_DEG)
    if not all(c.klass == "water" for c in store.classify_m([0.0, wp_m[0], goal_m[0]], [0.0, wp_m[1], goal_m[1]])):
        raise UsvGuidanceError(f"the chart demo sails from Annapolis Roads ({CHART_DEMO_START_DEG[0]:.4f} N "
                               f"{-CHART_DEMO_START_DEG[1]:.4f} W) under the Bay Bridge: the cell does not chart that "
                               f"as water for a 0.5 m draft (NOAA's US4MD81M does)", source=given)
    lines = ['name = "annapolis-under-the-bay-bridge"', "max_time_s = 6000.0",
             f"safe_distance_m = {USV.safe_distance_m}", f"collision_distance_m = {USV.collision_distance_m}",
             "[chart]", f"enc = [{json.dumps(str(cell))}]", f"draft_m = {USV.draft_m}", f"ukc_m = {USV.ukc_m}",
             f"air_draft_m = {USV.air_draft_m}", f"cell_size_m = {USV.cell_size_m}",
             "[[vessel]]", 'name = "USV"', f"start_deg = {list(CHART_DEMO_START_DEG)}",
             f"waypoints_deg = [{list(CHART_DEMO_WAYPOINT_DEG)}]", f"goal_deg = {list(CHART_DEMO_GOAL_DEG)}",
             f"speed_mps = {USV.speed_mps}", f"heading_deg = {float(bearing_deg(*wp_m)):.1f}", 'guidance = "mavlink"',
             f"max_turn_rate_deg_s = {USV.turn_rate_deg_s}", f"max_accel_mps2 = {USV.accel_mps2}"]
    for name, mmsi, cog, speed, fraction, beyond in CHART_DEMO_SHIPS:
        a, b = meeting_track_deg(frame, (0.0, 0.0), wp_m, USV, cog, speed, fraction, beyond)
        lines += ["[[vessel]]", f'name = "{name}"', f"start_deg = {a}", f"goal_deg = {b}", f"speed_mps = {speed}",
                  f"heading_deg = {cog}", 'guidance = "straight"', f"mmsi = {mmsi}", "length_m = 90.0",
                  "beam_m = 16.0"]
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "demo_chart.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


_GIVEN: set[int] = set()


def free_udp_port() -> int:
    """A UDP port on 127.0.0.1 that is free now and that this process has not handed out
    before: the probe socket is closed before the port is used, so the kernel may offer the
    same number to the next probe (two processes then fight over one port)."""
    for _ in range(1000):
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        if port not in _GIVEN:
            _GIVEN.add(port)
            return port
    raise UsvGuidanceError("no free UDP port on 127.0.0.1")


def closest_approach(track_a: list, track_b: list) -> tuple[float, float, tuple, tuple]:
    """Closest approach of two tracks ``[t, e, n, ...]`` sampled at the same times, straight lines between."""
    best = (math.inf, 0.0, (0.0, 0.0), (0.0, 0.0))
    for (a0, a1), (b0, b1) in zip(zip(track_a, track_a[1:]), zip(track_b, track_b[1:])):
        dt = a1[0] - a0[0]
        if dt <= 0:
            continue
        sep, tc, pa, pb = step_closest_approach(a0[1:3], a1[1:3], b0[1:3], b1[1:3], dt)
        if sep < best[0]:
            best = (sep, a0[0] + tc, pa, pb)
    return best


def summarize(record: dict, arrive_m: float = 25.0) -> dict:
    """What a SITL record says of the run. ``arrived``: the daemon said "mission complete" with
    the boat within ``arrive_m`` of the last waypoint then (a ship still carrying her way when
    she stops goes on past it: where she ends is ``distance_to_goal_m``)."""
    boat = record["vessels"][0]
    route = boat["route_m"]
    end = boat["track"][-1] if boat["track"] else [0.0, *boat["start_m"]]
    dist_goal = math.hypot(end[1] - route[-1][0], end[2] - route[-1][1]) if route else math.inf
    said = [t for t in record["received_texts"] if t[1] == 191]
    complete = next((t for t, _, text in said if text.startswith("mission complete")), None)
    then = next((p for p in boat["track"] if complete is not None and p[0] >= complete), end)
    dist_then = math.hypot(then[1] - route[-1][0], then[2] - route[-1][1]) if route else math.inf
    ships = []
    for ship in record["vessels"][1:]:
        sep, t, pa, pb = closest_approach(boat["track"], ship["track"])
        ships.append({"name": ship["name"], "mmsi": ship["mmsi"], "min_separation_m": sep, "t_s": t,
                      "boat_m": pa, "ship_m": pb})
    encounters = [{"t_s": t, "text": text} for t, _, text in said if " with " in text]
    return {"arrived": complete is not None and dist_then <= arrive_m, "mission_complete_t_s": complete,
            "distance_to_goal_m": dist_goal, "grounded": boat.get("grounded", False), "ships": ships,
            "min_separation_m": min((s["min_separation_m"] for s in ships), default=math.inf),
            "safe_distance_m": record["safe_distance_m"], "encounters": encounters,
            "t_end_s": record["t_end_s"], "guided_setpoints": record["guided_setpoints"]}


def plot_record(record: dict, scenario_path: Path, summary: dict, out_png: Path) -> Path:
    from usv_guidance.sim.plot import TrackView, plot_tracks

    scn = load_scenario(scenario_path)
    boat = record["vessels"][0]
    views = []
    encs = []
    for e in summary["encounters"]:
        row = min(boat["track"], key=lambda r: abs(r[0] - e["t_s"]))
        kind, _, action = e["text"].partition(": ")
        encs.append({"event": "start", "east_m": row[1], "north_m": row[2], "type": kind, "action": action})
    for k, v in enumerate(record["vessels"]):
        route = [tuple(w) for w in v["route_m"]]
        label = f"{v['name']} ({'daemon + SITL' if k == 0 else v['guidance']})"
        views.append(TrackView(label, v["track"], route[-1] if route else None, tuple(encs) if k == 0 else (),
                               tuple(route[:-1])))
    closest = [(0, k + 1, s["min_separation_m"], s["t_s"], s["boat_m"], s["ship_m"]) for k, s in enumerate(summary["ships"])]
    title = (f"{record['scenario']} over MAVLink: {'arrived' if summary['arrived'] else 'NOT arrived'}, "
             f"min separation {summary['min_separation_m']:.0f} m (safe {summary['safe_distance_m']:g} m)")
    return plot_tracks(scn.grid.build(), views, closest, summary["safe_distance_m"], title, out_png)


def plot_record_on_chart(record: dict, scn, summary: dict, out_png: Path) -> Path:
    """The run on the nautical chart: the true tracks in degrees over the cell's land, depth
    bands and hazards."""
    import numpy as np

    from usv_guidance.charts.plot import plot_chart
    from usv_guidance.geo import LocalFrame

    frame = LocalFrame(*scn.grid.geo_origin)
    tracks = {}
    for v in record["vessels"]:
        rows = np.asarray(v["track"], dtype=float).reshape(-1, 5)
        lat, lon = frame.enu2geodetic(rows[:, 1], rows[:, 2])
        tracks[f"{v['name']} ({'daemon + SITL' if v['guidance'] == 'mavlink' else v['guidance']})"] = list(
            zip(np.atleast_1d(lat), np.atleast_1d(lon)))
    own = next(iter(tracks.values()))     # the boat's waters, a kilometre round: the ships may sail on beyond
    pad = 0.01
    lat_all, lon_all = [p[0] for p in own], [p[1] for p in own]
    bbox = (min(lat_all) - pad, min(lon_all) - pad, max(lat_all) + pad, max(lon_all) + pad)
    title = (f"{record['scenario']} over MAVLink on {scn.grid.chart.features().cells.describe()}: "
             f"{'arrived' if summary['arrived'] else 'NOT arrived'}, min separation {summary['min_separation_m']:.0f} m "
             f"(safe {summary['safe_distance_m']:g} m) -- NOT FOR NAVIGATION")
    return plot_chart(scn.grid.chart.features(), out_png, bbox_deg=bbox, tracks_deg=tracks, title=title)


def run_demo(out_dir: Path, speedup: float = 10.0, timeout_s: float | None = None, scenario: Path | None = None,
             plot: bool = True, echo=print, fence_margin_m: float = 20.0, ais_nmea: bool = False,
             lockstep: bool = False, chart: Path | None = None, signing: bool = True, radar: bool = False) -> dict:
    """Run the demo; with ``ais_nmea`` the traffic goes only as NMEA over UDP (no AIS_VESSEL),
    to the daemon's ``--ais udp://`` source, as from a receiver beside the autopilot. With
    ``lockstep`` the SITL's time waits for each setpoint (``usv-sitl --lockstep``): the same
    run on a busy machine as on an idle one. With ``chart`` (an S-57 cell) the chart demo:
    the daemon is given the chart and no mission file (it downloads the autopilot's), the
    SITL grounds her where the chart says, and the plot is drawn on the chart. With ``signing``
    (the default: the demo controls both ends) a fresh key is written to ``demo.key`` and the
    SITL, the daemon and the demo's ground station sign with it (``--signing-key``), as a
    boat should be set up; ``signing=False`` runs the link unauthenticated."""
    if chart is not None:
        scenario = chart_demo_scenario(chart, out_dir)
    from usv_guidance.link import tlog as tlog_file
    from usv_guidance.link.mav import StatusTextJoiner, mavutil
    from usv_guidance.daemon.mission_client import MissionDownload

    scenario = scenario or demo_scenario_path()
    scn = load_scenario(scenario)
    scn.sitl_boat()          # a scenario the SITL cannot sail is refused here, in one line, before anything starts
    out_dir.mkdir(parents=True, exist_ok=True)
    record_path, tlog_path = out_dir / "record.json", out_dir / "demo.tlog"
    daemon_tlog = out_dir / "daemon.tlog"
    log_sitl, log_daemon = out_dir / "sitl.log", out_dir / "daemon.log"
    for p in (record_path, tlog_path, daemon_tlog, out_dir / "demo.mcap"):
        if p.exists():
            p.unlink()
    p_daemon, p_gcs = free_udp_port(), free_udp_port()
    gcs = mavutil.mavlink_connection(f"udpin:127.0.0.1:{p_gcs}")
    key_args: list[str] = []
    sitl_key_args = ["--no-signing"]
    if signing:
        from usv_guidance.link import signing as mav_signing

        key_path = out_dir / "demo.key"
        mav_signing.enable(gcs.mav, mav_signing.new_key_file(key_path), sign_outgoing=True)
        key_args = sitl_key_args = ["--signing-key", str(key_path)]
    tlog = tlog_file.TlogWriter(tlog_path)
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    sitl_cmd = [sys.executable, "-m", "sitl_bridge.cli", "--scenario", str(scenario), "--speedup", str(speedup),
                "--out", f"udpout:127.0.0.1:{p_daemon}", "--out", f"udpout:127.0.0.1:{p_gcs}",
                "--record", str(record_path), "--max-time-s", str(scn.max_time_s), "-v", *sitl_key_args]
    if lockstep:
        sitl_cmd.append("--lockstep")
    plan = scenario.with_suffix(".plan")
    mission = plan if plan.exists() else scenario  # the operator's QGC plan, rocks as exclusion fences
    daemon_cmd = [sys.executable, "-m", "usv_guidance.cli", "run", "--connect", f"udpin:127.0.0.1:{p_daemon}",
                  "--arm", "--safe-distance-m", str(scn.safe_distance_m), "--fence-margin-m", str(fence_margin_m),
                  "--tlog", str(daemon_tlog), "--mcap", str(out_dir / "demo.mcap"), *key_args]
    if scn.grid.chart is not None:   # the chart is the static world; the mission is the autopilot's
        c = scn.grid.chart
        boat = next(v for v in scn.vessels if v.guidance == "mavlink")
        config = out_dir / "daemon.toml"     # the daemon told the boat it steers: her speed and turn rate
        config.write_text(f"cruise_speed_mps = {boat.speed_mps}\nmax_turn_rate_deg_s = {boat.max_turn_rate_deg_s}\n"
                          f"max_accel_mps2 = {boat.max_accel_mps2}\n")
        daemon_cmd += ["--chart", *c.enc, "--draft-m", str(c.draft_m), "--ukc-m", str(c.ukc_m), "--config", str(config)]
        if c.air_draft_m is not None:
            daemon_cmd += ["--air-draft-m", str(c.air_draft_m)]
    else:
        daemon_cmd += ["--mission", str(mission)]
    if ais_nmea:
        p_ais = free_udp_port()
        sitl_cmd += ["--no-ais-vessel", "--ais-nmea", f"udpout:127.0.0.1:{p_ais}"]
        daemon_cmd += ["--ais", f"udp://127.0.0.1:{p_ais}"]
    if radar:
        p_radar = free_udp_port()
        sitl_cmd += ["--radar-out", f"udpout:127.0.0.1:{p_radar}"]
        daemon_cmd += ["--radar", f"udp://127.0.0.1:{p_radar}"]
    # numba compiles the planner's kernels once per install (about 20 s) and caches them on disk:
    # done here, before the clock starts, the daemon loads them from the cache in under a second,
    # and a first run on a new machine sails as every later one does (not with the traffic
    # already under way while the daemon compiles)
    from usv_guidance.warm import warm

    t_warm = time.monotonic()
    if warm(jobs=min(2, os.cpu_count() or 1)):      # a first run: two cores compile it in 16 s, one in 25
        echo(f"compiled the planner's kernels in {time.monotonic() - t_warm:.0f} s (once per install; cached)")
    echo(f"starting the SITL (x{speedup:g}) and the daemon on 127.0.0.1:{p_daemon}; ground-station stream on "
         f"127.0.0.1:{p_gcs} -> {tlog_path}; " + (f"MAVLink 2 signed with the new key {key_args[1]}" if key_args else
                                                  "the link unauthenticated (--no-signing)"))
    with open(log_daemon, "w") as ld, open(log_sitl, "w") as ls:
        daemon = subprocess.Popen(daemon_cmd, stdout=ld, stderr=subprocess.STDOUT, env=env)
        time.sleep(0.3)
        sitl = subprocess.Popen(sitl_cmd, stdout=ls, stderr=subprocess.STDOUT, env=env)
        # lock-stepped, a busy machine slows the run down instead of changing it: more wall time
        limit = timeout_s if timeout_s is not None else scn.max_time_s / speedup * (4.0 if lockstep else 1.0) + 30.0
        t0 = time.monotonic()
        done_reason = "timeout"
        joiner = StatusTextJoiner()
        download: MissionDownload | None = None

        def send(msgs) -> None:   # the ground station's own frames go into its log too
            for m in msgs:
                gcs.mav.send(m)
                tlog.write(m.get_msgbuf())

        try:
            while time.monotonic() - t0 < limit:
                msg = gcs.recv_match(blocking=True, timeout=0.2)
                if msg is not None and msg.get_type() != "BAD_DATA":
                    tlog.write(msg.get_msgbuf())
                    if download is None and msg.get_type() == "HEARTBEAT" and msg.get_srcComponent() == 1:
                        download = MissionDownload(msg.get_srcSystem(), msg.get_srcComponent())
                        send(download.start(gcs.mav, time.monotonic()))
                    elif download is not None:
                        send(download.on_message(gcs.mav, msg, time.monotonic()))
                if download is not None:
                    send(download.poll(gcs.mav, time.monotonic()))
                if sitl.poll() is not None:
                    done_reason = "the SITL stopped"
                    break
                if daemon.poll() is not None:
                    done_reason = "the daemon stopped"
                    break
                text = joiner.feed(msg) if msg is not None and msg.get_type() == "STATUSTEXT" else None
                if text is not None:
                    echo(f"  [{msg.get_srcComponent():>3}] {text}")
                    if text.startswith("mission complete"):
                        done_reason = "mission complete"
                        break
        finally:
            for proc in (sitl, daemon):
                if proc.poll() is None:   # SIGTERM: a SIGINT is ignored by a demo run from a background job
                    proc.send_signal(signal.SIGTERM)
            for proc in (sitl, daemon):
                try:
                    proc.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    proc.kill()
            tlog.close()
            gcs.close()
    if daemon_tlog.exists():   # what the daemon sent, whole, in place of the copies the autopilot routed on
        ours = [r for r in tlog_file.read(daemon_tlog)
                if tlog_file.source(r[1])[1] == mavutil.mavlink.MAV_COMP_ID_ONBOARD_COMPUTER]
        ids = {tlog_file.source(f) for _, f in ours}
        tlog_file.write(tlog_path, [r for r in tlog_file.read(tlog_path) if tlog_file.source(r[1]) not in ids] + ours)
    if not record_path.exists():
        prefix = "usv-sitl: error: "
        said = [ln.removeprefix(prefix) for ln in log_sitl.read_text(errors="replace").splitlines()
                if ln.startswith(prefix)] if log_sitl.exists() else []
        raise UsvGuidanceError(f"the SITL wrote no record ({said[-1]}); see {log_sitl}"
                               if said else f"the SITL wrote no record; see {log_sitl}")
    record = json.loads(record_path.read_text())
    summary = summarize(record, arrive_m=max(25.0, scn.grid.cell_size_m))   # the guidance's: half a cell, or WP_RADIUS
    summary["ended_because"] = done_reason
    if plot:
        summary["plot"] = str(plot_record(record, scenario, summary, out_dir / "demo.png"))
        if scn.grid.chart is not None:
            summary["chart_plot"] = str(plot_record_on_chart(record, scn, summary, out_dir / "demo_chart.png"))
    summary["tlog"] = str(tlog_path)
    if (out_dir / "demo.mcap").exists():
        summary["mcap"] = str(out_dir / "demo.mcap")
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=1, default=str))
    return summary
