"""Command-line interface: ``usv-guidance SUBCOMMAND ...``.

User mistakes (bad files, bad arguments) end in one line on stderr and exit 2;
``main`` never lets a traceback reach the user for them.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from usv_guidance import __version__
from usv_guidance.cli_ais import cmd_ais
from usv_guidance.cli_chart import _chart_flags, _vessel_depth_flags, chart_features_of, cmd_chart
from usv_guidance.errors import UsvGuidanceError
from usv_guidance.wording import counted

log = logging.getLogger("usv_guidance")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line and exit 2, as argparse does, with our prefix
        self.exit(2, f"usv-guidance: error: {message}\n")


def create_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="usv-guidance", description="LSDA-APF guidance for unmanned surface vessels.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output (-vv: every decision)")
    # -v after the command too ("usv-guidance simulate -v", as the docs write it): the same count,
    # SUPPRESS so that a command's own default never overwrites one given before it
    verbose = _Parser(add_help=False)
    verbose.add_argument("-v", "--verbose", action="count", default=argparse.SUPPRESS,
                         help="more log output: each encounter as it opens and closes (-vv: every decision)")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    sim = sub.add_parser(
        "simulate", parents=[verbose],
        help="run a scenario file in the in-process simulator",
        description="Run a scenario (TOML) in the deterministic in-process simulator and report who arrived, "
        "who met whom and what the rules made each vessel do. Exit 0 when the simulation ran, whatever its "
        "outcome; 2 on a bad file.",
    )
    sim.add_argument("scenario", type=Path, help="scenario file (.toml), e.g. mission_files/scenarios/head_on.toml")
    sim.add_argument("--planner", choices=["lsda-apf", "apf"], help="replace the guidance of every non-straight vessel")
    sim.add_argument("--json", type=Path, metavar="OUT.json", help="write the full result (tracks included) as JSON")
    sim.add_argument("--json-indent", type=int, default=None, metavar="N",
                     help="indent the JSON by N spaces, for people (default: compact, a third the size)")
    sim.add_argument("--plot", type=Path, metavar="OUT.png", help="write a trajectory plot")
    sim.add_argument("--mcap", type=Path, metavar="OUT.mcap",
                     help="record what the first guided vessel sees and decides, and every vessel's true place, "
                     "for Foxglove (the daemon's channels, and /truth)")
    sim.add_argument("--sea", type=int, nargs="?", const=1, default=None, metavar="SEED",
                     help="sail in the imperfect world (AIS through the tracker, GNSS noise, a slower hull, a current): "
                          "the scenario's [sea] with this seed (default 1), or the sea of the scale nearest its safe distance")
    sim.add_argument("--astar", action="store_true",
                     help="compare each guided vessel's track with the A* path on the same grid (Table 3)")
    sim.set_defaults(handler=cmd_simulate)

    from usv_guidance.link.endpoints import FORMS

    run = sub.add_parser(
        "run", parents=[verbose],
        help="run the guidance daemon beside an autopilot (MAVLink)",
        description="Steer a boat through its mission with LSDA-APF: positions and AIS_VESSEL traffic in, "
        "GUIDED velocity + heading setpoints out. Without --mission the mission is downloaded from the autopilot. "
        "Stops the boat when positions stop coming (3 s) and fails over to a second link.",
        epilog=f"Connection strings: {FORMS}.",
    )
    run.add_argument("--connect", action="append", required=True, metavar="URL",
                     help="autopilot link, e.g. udpin:0.0.0.0:14550; give twice for primary + backup")
    run.add_argument("--baud", type=int, default=57600, help="serial baud rate (default 57600)")
    run.add_argument("--mission", type=Path, metavar="FILE",
                     help="a QGroundControl mission (.plan or QGC WPL 110; its fences become the chart) or a "
                     "scenario (.toml); default: download the autopilot's mission")
    run.add_argument("--fence-margin-m", type=float, help="water kept from mission fences (default: the safe distance)")
    run.add_argument("--config", type=Path, metavar="FILE.toml", help="daemon and planner parameters")
    run.add_argument("--signing-key", type=Path, metavar="FILE",
                     help="MAVLink 2 signing: sign what the daemon sends and accept only frames signed with this "
                          "key (64 hex digits, or a passphrase as MAVProxy's 'signing setup'); others are counted "
                          "and dropped")
    run.add_argument("--rate-hz", type=float, help="control rate (default 2)")
    run.add_argument("--safe-distance-m", type=float, help="the safe distance m (default 50)")
    run.add_argument("--system-id", "--autopilot-sysid", dest="system_id", type=int, metavar="ID",
                     help="pin the autopilot: the vehicle's MAVLink system id (its SYSID_THISMAV); the daemon "
                          "serves only that autopilot and speaks as it from the first packet (default: the first "
                          "surface-boat autopilot heard; any other is ignored and said in a STATUSTEXT)")
    run.add_argument("--arm", action="store_true", default=None, help="arm the boat and select GUIDED once, at start; an operator's later mode change or "
                          "disarm is obeyed (the daemon stands by until GUIDED is selected again), and after an "
                          "autopilot reboot the daemon waits for the operator to arm and select GUIDED")
    run.add_argument("--ais", action="append", default=[], metavar="SOURCE",
                     help="NMEA AIS receiver: udp://0.0.0.0:10110, tcp://HOST:PORT, file://REC.nmea or "
                     "serial:///dev/ttyUSB0[?baud=38400] (repeatable; a multiplexer's radar TTM/TLL on it are "
                     "taken too)")
    run.add_argument("--radar", action="append", default=[], metavar="SOURCE",
                     help="a radar's ARPA targets as NMEA TTM/TLL, in the same forms as --ais (a radar's serial "
                     "port: serial:///dev/ttyUSB1?baud=4800); targets without AIS are tracked and avoided, one seen "
                     "by both is one target (docs/daemon.md, radar) (repeatable)")
    run.add_argument("--ais-replay-speed", type=float, default=1.0, help="speed of file:// replays (default 1)")
    run.add_argument("--foxglove", metavar="[HOST:]PORT",
                     help="serve a live view for the Foxglove app (foxglove-sdk WebSocket) on 127.0.0.1 unless a host "
                     "is given: the own ship, each track with its sources and uncertainty, the encounters, every "
                     "decision with its candidates and costs, the mission, the chart and the daemon's texts "
                     "(docs/daemon.md, Foxglove)")
    run.add_argument("--mcap", type=Path, metavar="FILE.mcap", help="record the same channels to an MCAP file")
    run.add_argument("--max-time-s", type=float, help="stop after this many wall-clock seconds")
    run.add_argument("--tlog", type=Path, metavar="FILE.tlog",
                     help="record every MAVLink frame received and sent (MAVProxy's .tlog format)")
    _chart_flags(run)
    run.add_argument("--open-water", action="store_true", default=None,
                     help="with no --chart and no fence, --arm still sails: the operator says the water is open "
                          "(without it the daemon refuses to arm a boat that cannot see the rocks)")
    run.set_defaults(handler=cmd_run)

    mis = sub.add_parser(
        "mission", parents=[verbose],
        help="read a QGroundControl mission (.plan or QGC WPL 110): summary, JSON, plot, global path",
        description="Read a mission file, say what the boat will make of it (waypoints, speeds, holds, fences, "
        "warnings for commands a boat ignores), plan the global path around the fences (A*, line of sight) and "
        "optionally save it again as a .plan. Exit 2 with one line on a bad file.",
    )
    mis.add_argument("file", type=Path, help="a .plan (JSON) or QGC WPL 110 waypoint file")
    mis.add_argument("--json", action="store_true", help="print JSON instead of the summary")
    mis.add_argument("--plot", type=Path, metavar="OUT.png", help="draw the mission, the fences and the global path")
    mis.add_argument("--margin-m", type=float, default=50.0, help="water kept from every fence (default 50 m)")
    mis.add_argument("--cell-size-m", type=float, help="chart cell size (default: from the mission's scale)")
    mis.add_argument("--speed-mps", type=float, default=2.0, help="speed where the file sets none (default 2)")
    mis.add_argument("--save", type=Path, metavar="OUT.plan", help="write the mission as a QGroundControl .plan")
    _chart_flags(mis)
    mis.set_defaults(handler=cmd_mission)

    ais = sub.add_parser(
        "ais", parents=[verbose],
        help="decode NMEA AIS (!AIVDM) and radar targets (TTM/TLL) from a file or a live source and list the vessels",
        description="Decode AIS sentences (pyais) and a radar's ARPA targets (TTM, TLL: pynmea2) and list each vessel "
        "once (MMSI, name, last position, COG, SOG, age, dimensions, and the sensors that saw her: ais, radar or "
        "both), with the count of dropped sentences by reason. A TTM's range and bearing are taken from the own "
        "ship's position in the same input (RMC, GGA, GLL); a radar target that moves as an AIS vessel does is "
        "that vessel, one without is listed with no MMSI. A file is read whole, with the times of its tag blocks "
        "and sentences; a live source (udp://, tcp://, serial://) is listened to for --seconds.",
    )
    ais.add_argument("source", help="FILE, file://FILE, udp://HOST:PORT, tcp://HOST:PORT or serial://DEVICE")
    ais.add_argument("--json", action="store_true", help="print JSON")
    ais.add_argument("--seconds", type=float, default=10.0, help="how long to listen to a live source (default 10)")
    ais.set_defaults(handler=cmd_ais)

    ev = sub.add_parser(
        "evaluate", parents=[verbose],
        help="run a suite of scenarios (paper, imazu, random or a folder) and report metrics and COLREGS compliance",
        description="Run every scenario of a suite in the simulator, in parallel, and report collisions, near "
        "misses, minimum separation, arrival, time, path efficiency, inflection points, cost (Eq. 15) and the "
        "COLREGS compliance of each encounter. Writes results.csv, results.json, summary plots and (unless "
        "--no-plots) a plot per scenario to --out. Exit 0 when the suite ran, whatever its outcome.",
    )
    ev.add_argument("suite", help="paper | imazu | random | real-water | trafficgen DIR | a folder of scenario files (.toml)")
    ev.add_argument("folder", nargs="?", type=Path, metavar="DIR",
                    help="trafficgen: a folder of maritime-schema traffic situations (*.json, DNV trafficgen's output)")
    ev.add_argument("--chart", type=Path, metavar="US4MD81M.000",
                    help="real-water suite: NOAA cell US4MD81M (Chesapeake Bay at Annapolis), the chart its passages "
                         "sail in")
    ev.add_argument("--planner", choices=["lsda-apf", "apf"], help="replace the guidance of every guided vessel")
    ev.add_argument("--workers", type=int, default=None, help="processes on this machine (default: one per core)")
    ev.add_argument("--scheduler", metavar="ADDRESS", help="run on a Dask distributed cluster, e.g. tcp://10.0.0.5:8786")
    ev.add_argument("--out", type=Path, help="where to write (default ./eval_out/SUITE)")
    ev.add_argument("--seed", type=int, default=1, help="random suite: the seed (default 1)")
    ev.add_argument("--count", type=int, default=100, help="random suite: how many scenarios (default 100)")
    ev.add_argument("--kind", default="mixed", help="random suite: mixed (default), head-on, crossing-starboard, "
                    "crossing-port, overtaking or overtaken")
    ev.add_argument("--obstacles", action="store_true", help="random suite: add islets off the own track")
    ev.add_argument("--scale", choices=["ship", "usv", "model"], default="ship",
                    help="imazu and random suites: ship (1 NM = 1852 m, 5 m/s, default), usv (2 m/s, 30 m safe "
                    "distance, 15 deg/s) or model (the paper's 1 m cells and knots); at each scale the planner derives "
                    "every time threshold from the vessel's own speed and turn rate")
    ev.add_argument("--no-plots", action="store_true", help="no plot per scenario (the summary plots are written)")
    ev.add_argument("--markdown", type=Path, metavar="FILE.md",
                    help="also write the table as Markdown, headed by the command that made it")
    ev.add_argument("--sea", type=int, nargs="?", const=1, default=None, metavar="SEED",
                    help="every run in the imperfect world of --scale (usv_guidance.eval.sea_suite): AIS per ITU-R "
                         "M.1371 through the tracker, GNSS noise, a hull at 60 %% of its model, a current, targets that "
                         "turn, turn late the wrong way or stop; seeds SEED + run index (default 1)")
    ev.set_defaults(handler=cmd_evaluate)

    demo = sub.add_parser(
        "demo", parents=[verbose],
        help="sail the built-in mission: SITL + daemon over UDP, summary, plot and .tlog",
        description="Start the SITL autopilot and the guidance daemon as two processes on 127.0.0.1, sail the "
        "built-in harbour mission (a head-on ferry, a crossing cargo ship, two islets) faster than real time, and "
        "write demo.png, demo.tlog, demo.mcap (the daemon's view, for Foxglove), record.json and summary.json.",
    )
    demo.add_argument("--out-dir", type=Path, default=Path("demo_out"), help="where to write (default ./demo_out)")
    demo.add_argument("--speedup", type=float, default=None,
                      help="simulated seconds per wall second, at most (default 40; 30 with --chart, 10 with --wall-clock)")
    clock = demo.add_mutually_exclusive_group()
    clock.add_argument("--lockstep", action="store_true", default=True,
                       help="the default: the SITL's time waits for each of the daemon's setpoints, so the run is "
                            "the same on a busy machine as on an idle one, and the same every time")
    clock.add_argument("--wall-clock", dest="lockstep", action="store_false",
                       help="the SITL runs on the wall clock x speedup, as an autopilot runs, whatever the daemon "
                            "does: the numbers then vary from run to run (README)")
    demo.add_argument("--scenario", type=Path, help="another scenario with a guidance = \"mavlink\" vessel")
    demo.add_argument("--chart", type=Path, metavar="CELL.000",
                      help="sail on a nautical chart: from Annapolis Roads across the Chesapeake to Kent Island on "
                           "NOAA cell US4MD81M (NOAA's ENC download pages), with a ferry and a cargo ship; the daemon "
                           "is given the chart and downloads its mission; also writes demo_chart.png")
    demo.add_argument("--ais-nmea", action="store_true",
                      help="send the traffic as NMEA !AIVDM over UDP to the daemon's --ais, not as AIS_VESSEL")
    demo.add_argument("--radar", action="store_true",
                      help="the SITL's radar also sends every vessel as ARPA targets (NMEA TTM over UDP) to the "
                           "daemon's --radar; a --scenario vessel without an mmsi is seen by the radar alone")
    demo.add_argument("--no-signing", action="store_true",
                      help="run the link unauthenticated (default: SITL, daemon and ground station sign with a new "
                           "key written to OUT_DIR/demo.key)")
    demo.set_defaults(handler=cmd_demo)

    chart = sub.add_parser(
        "chart", parents=[verbose],
        help="read S-57 chart cells for a draft: summary, point queries, plot",
        description="Read IHO S-57 ENC cells (NAME.000; GDAL applies the updates NAME.001, ... beside it) for a "
        "vessel's draft, under-keel clearance and air draft, and say what each point is: land, shallow (less "
        "than draft + clearance, or depth unknown), hazard (rock, wreck, obstruction, construction, a bridge or "
        "cable too low) or water, with the depth range or the object. NOT FOR NAVIGATION. Exit 2 with one line "
        "on a bad cell or argument.",
        epilog="Cells: NOAA's ENC download pages (US waters) or your country's hydrographic office.",
    )
    chart.add_argument("cells", nargs="+", type=Path, metavar="CELL", help="S-57 cells (.000; updates are applied)")
    _vessel_depth_flags(chart, draft_required=True)
    chart.add_argument("--query", nargs="+", default=[], metavar="LAT,LON",
                       help="points to classify, decimal degrees (north and east positive)")
    chart.add_argument("--query-file", type=Path, metavar="FILE.csv", help="one 'lat,lon' per line ('#' comments)")
    chart.add_argument("--plot", type=Path, metavar="OUT.png", help="draw the chart (S-52-like day colours)")
    chart.add_argument("--bbox", metavar="S,W,N,E", help="the plot's extent, decimal degrees")
    chart.set_defaults(handler=cmd_chart)
    return parser


def cmd_simulate(args: argparse.Namespace) -> int:
    from usv_guidance.scenario import load_scenario
    from usv_guidance.sim.world import simulate

    if args.json_indent is not None and not 0 <= args.json_indent <= 16:
        raise UsvGuidanceError(f"--json-indent must be 0 to 16, not {args.json_indent}")
    if _sea_seed(args) is not None:
        from usv_guidance.eval.sea_suite import scenario_with_sea
        from usv_guidance.scenario import parse_scenario, read_scenario_table

        scn = parse_scenario(scenario_with_sea(read_scenario_table(args.scenario), args.sea), source=str(args.scenario))
    else:
        scn = load_scenario(args.scenario)
    view = _sim_view(args.mcap, scn) if args.mcap is not None else None
    try:
        result = simulate(scn, planner=args.planner, observer=view)
    finally:
        if view is not None:
            view.close()
    data = result.to_json()
    astar_paths = {}
    if args.astar:
        from usv_guidance.sim.reference import astar_reference

        grid = scn.grid.build()
        for v, spec in zip(data["vessels"], scn.vessels):
            if v["guidance"] != "straight" and spec.goal_m is not None:
                ref = astar_reference(grid, spec.start_m, spec.goal_m)
                v["astar"] = ref
                if ref:
                    astar_paths[f"A* for {spec.name}"] = ref["path_m"]
    sep = data["min_separation_m"]
    print(f"scenario {scn.name}: {counted(len(scn.vessels), 'vessel')}, {data['t_end_s']:.0f} s simulated, "
          f"{data['collisions']} collisions, min separation "
          f"{'n/a' if sep is None else f'{sep:.2f} m'} (safe distance {scn.safe_distance_m:g} m)")
    for v in data["vessels"]:
        status = "arrived" if v["reached_goal"] else (
            "COLLIDED" if v["collided"] else "GROUNDED" if v["grounded"] else f"not arrived ({v['final_reason']})")
        print(f"  {v['name']:<10} {v['guidance']:<9} {status:<12} t={v['time_s']:.0f} s  "
              f"path {v['path_length_m']:.2f} m  inflections {v['inflection_points']}  cost {v['cost']['total']:.1f}")
        if v.get("astar"):
            a = v["astar"]
            print(f"      A* on the same grid: path {a['path_length_m']:.2f} m  inflections {a['inflection_points']}")
        if v["discrimination_steps"]:
            print(f"      escaped a local minimum ({v['discrimination_steps']} steps with v_status true)")
        for e in v["encounters"]:
            if e["event"] in ("start", "rule17"):
                print(f"      t={e['t_s']:>5.0f} s  {e['type']} with {e['other']}: {e['action']}")
        reopened = sum(e["event"] == "reopen" for e in v["encounters"])
        if reopened:
            print(f"      {reopened} encounter(s) re-opened (same meeting, class kept)")
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        separators = None if args.json_indent is not None else (",", ":")
        args.json.write_text(json.dumps(data, indent=args.json_indent, separators=separators, allow_nan=False))
        print(f"wrote {args.json}")
    if args.plot:
        from usv_guidance.sim.plot import plot_result

        print(f"wrote {plot_result(result, args.plot, extra_paths=astar_paths)}")
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    from usv_guidance.daemon.config import ConfigError, load_config, mission_from_file
    from usv_guidance.daemon.core import GuidanceDaemon
    from usv_guidance.link.endpoints import parse_endpoint
    from usv_guidance.daemon.runner import run

    if len(args.connect) > 2:
        raise ConfigError("at most two links: a primary and a backup", field="--connect")
    endpoints = [parse_endpoint(u, args.baud) for u in args.connect]
    config = load_config(args.config, rate_hz=args.rate_hz, safe_distance_m=args.safe_distance_m, arm=args.arm,
                         fence_margin_m=args.fence_margin_m, system_id=args.system_id,
                         signing_key_file=str(args.signing_key) if args.signing_key is not None else None,
                         chart_margin_m=args.chart_margin_m, open_water=args.open_water)
    enc = chart_features_of(args)
    if enc is not None:
        log.info("chart: %s, read for a safety depth of %g m (draft %g m + clearance %g m)", enc.cells.describe(),
                 enc.vessel.safety_depth_m, enc.vessel.draft_m, enc.vessel.ukc_m)
    mission = mission_from_file(args.mission, config, enc) if args.mission is not None else None
    from usv_guidance.daemon.ais_sources import open_ais_source, parse_ais_source

    ais = [open_ais_source(parse_ais_source(s), args.ais_replay_speed) for s in args.ais]
    ais += [open_ais_source(parse_ais_source(s, "--radar"), args.ais_replay_speed) for s in args.radar]
    daemon = GuidanceDaemon(config, n_links=len(endpoints), mission=mission, chart=enc)
    tlog = None
    if args.tlog is not None:
        from usv_guidance.link.tlog import TlogWriter

        try:
            tlog = TlogWriter(args.tlog)
        except OSError as err:
            raise ConfigError(f"cannot write: {err.strerror}", source=str(args.tlog), field="--tlog") from None
    view = _daemon_view(args, daemon)
    try:
        return run(endpoints, daemon, max_wall_s=args.max_time_s, ais_sources=ais, tlog=tlog)
    finally:
        if view is not None:
            view.close()


def _sim_view(path: Path, scn):
    """``simulate --mcap``: a ``view.sim_view.SimView`` writing ``path``."""
    from usv_guidance.view.sim_view import SimView

    try:
        return SimView(path, scn)
    except Exception as exc:
        raise UsvGuidanceError(f"cannot write: {exc}", source=str(path), field="--mcap") from None


def _daemon_view(args: argparse.Namespace, daemon):
    """``--foxglove [HOST:]PORT`` and ``--mcap FILE``: what the daemon decides, live and logged."""
    if args.foxglove is None and args.mcap is None:
        return None
    from usv_guidance.daemon.view import DaemonView
    from usv_guidance.view.foxglove_sink import FoxgloveSink, parse_serve

    serve = parse_serve(args.foxglove) if args.foxglove is not None else None
    try:
        sink = FoxgloveSink(mcap_path=args.mcap, serve=serve)
    except Exception as exc:        # a port taken, a file that cannot be written: one line, before sailing
        raise UsvGuidanceError(f"cannot open the Foxglove view: {exc}",
                               field="--foxglove" if serve is not None else "--mcap") from None
    if serve is not None:
        log.info("Foxglove live view on ws://%s:%d (open it in the Foxglove app: Open connection, Foxglove "
                 "WebSocket; layout docs/foxglove_layout.json)", serve[0], sink.port)
    if args.mcap is not None:
        log.info("recording the view to %s (MCAP)", args.mcap)
    daemon.out.view = DaemonView(sink, daemon.counters)
    return daemon.view


def cmd_mission(args: argparse.Namespace) -> int:
    from usv_guidance.mission import load_mission, save_plan
    from usv_guidance.mission.chart import build_chart
    from usv_guidance.mission.global_path import plan_global_path
    from usv_guidance.mission.report import mission_json, mission_text

    from usv_guidance.mission.chart import chart_problems
    from usv_guidance.mission.model import MissionError

    if not args.margin_m >= 0:
        raise UsvGuidanceError(f"must be 0 or more metres, not {args.margin_m:g}", field="--margin-m")
    enc = chart_features_of(args)
    m = load_mission(args.file)
    route, route_warnings = m.route(args.speed_mps)
    chart = path = None
    problems: list[str] = []
    no_path = None
    if route or not m.fences.empty:
        chart = build_chart(m, margin_m=args.margin_m, cell_size_m=args.cell_size_m, default_speed_mps=args.speed_mps,
                            enc=enc, chart_margin_m=args.chart_margin_m)
        problems, chart_warnings = chart_problems(chart)
        route_warnings = route_warnings + chart_warnings
        if route:
            try:
                path = plan_global_path(chart)
            except MissionError as exc:
                if not problems:
                    raise
                no_path = exc.message if not exc.field else f"{exc.field}: {exc.message}"
    data = mission_json(m, route_warnings, chart, path, args.speed_mps)
    if enc is not None:
        data["chart"] = {"cells": enc.cells.describe(), "safety_depth_m": enc.vessel.safety_depth_m,
                         "problems": problems, "no_path_around": no_path}
    if args.json:
        print(json.dumps(data, indent=1, allow_nan=False, default=str))
    else:
        print(mission_text(data))
        if enc is not None:
            print(f"  chart: {enc.cells.describe()}, safety depth {enc.vessel.safety_depth_m:g} m: "
                  + (f"{len(problems)} problem(s)" if problems else "every waypoint and leg in water"))
            for text in problems:
                print(f"  {text}")
            if problems:
                print(f"  path around: {no_path}" if no_path else
                      f"  path around (A* on the chart): {path.length_m:.0f} m, {counted(len(path.points_m), 'leg')}")
    if args.save:
        print(f"wrote {save_plan(m, args.save)}", file=sys.stderr if args.json else sys.stdout)
    if args.plot:
        if chart is None:
            raise UsvGuidanceError("nothing to plot: no waypoints and no fences", source=str(args.file))
        from usv_guidance.mission.plot import plot_mission

        out = plot_mission(chart, path, args.plot, title=f"{args.file.name}: {counted(len(route), 'waypoint')}")
        print(f"wrote {out}", file=sys.stderr if args.json else sys.stdout)
    return 1 if problems else 0


def suite_specs(args: argparse.Namespace) -> list[dict]:
    specs = _suite_specs(args)
    if _sea_seed(args) is not None:
        from usv_guidance.eval.scales import SCALES
        from usv_guidance.eval.sea_suite import with_sea

        specs = with_sea(specs, SCALES[args.scale], args.sea)
    return specs


def _sea_seed(args: argparse.Namespace) -> int | None:
    """``--sea``'s seed (None: still water); a negative one is refused, naming the flag."""
    seed = getattr(args, "sea", None)
    if seed is not None and seed < 0:
        raise UsvGuidanceError(f"must be 0 or more, not {seed}", field="--sea")
    return seed


def _suite_specs(args: argparse.Namespace) -> list[dict]:
    from importlib import resources

    from usv_guidance.eval.imazu import imazu_scenarios
    from usv_guidance.eval.random_suite import TYPES, random_scenarios
    from usv_guidance.eval.scales import SCALES
    from usv_guidance.scenario import parse_scenario, read_scenario_table

    if args.folder is not None and args.suite != "trafficgen":
        raise UsvGuidanceError(f"a folder is for the trafficgen suite, not {args.suite}", field=str(args.folder))
    if args.suite == "imazu":
        return imazu_scenarios(SCALES[args.scale])
    if args.suite == "real-water":
        from usv_guidance.charts.enc import read_cells
        from usv_guidance.eval.real_water import real_water_scenarios

        if args.chart is None:
            raise UsvGuidanceError("the real-water suite sails in NOAA cell US4MD81M: give --chart PATH/US4MD81M.000",
                                   field="--chart")
        cells = read_cells([args.chart], {})      # a bad cell is said here, once, not in every worker
        if "US4MD81M" not in cells.names[0]:
            raise UsvGuidanceError(f"the real-water suite's passages are in NOAA cell US4MD81M, not {cells.names[0]}",
                                   source=str(args.chart))
        return real_water_scenarios(str(args.chart.resolve()))
    if args.suite == "trafficgen":
        from usv_guidance.eval.trafficgen import trafficgen_scenarios

        if args.folder is None:
            raise UsvGuidanceError("give the folder of situations: evaluate trafficgen DIR", field="trafficgen")
        if not args.folder.is_dir():
            raise UsvGuidanceError("not a folder of traffic situations (*.json)", source=str(args.folder))
        return trafficgen_scenarios(args.folder, SCALES[args.scale], args.planner or "lsda-apf")
    if args.suite == "random":
        if args.kind != "mixed" and args.kind not in TYPES:
            raise UsvGuidanceError(f"--kind must be mixed or one of {', '.join(TYPES)}, not {args.kind!r}")
        if args.count < 1:
            raise UsvGuidanceError("--count must be at least 1")
        return random_scenarios(args.count, args.seed, args.kind, args.obstacles, SCALES[args.scale])
    folder = Path(str(resources.files("usv_guidance") / "data" / "scenarios")) if args.suite == "paper" else Path(args.suite)
    if not folder.is_dir():
        raise UsvGuidanceError("not paper, imazu, random or a folder of scenario files", source=str(folder))
    specs = []
    for path in sorted(folder.glob("*.toml")):
        data = read_scenario_table(path)
        parse_scenario(data, source=str(path))  # refuse a bad file now, naming it
        data.setdefault("name", path.stem)
        specs.append(data)
    if not specs:
        raise UsvGuidanceError("holds no scenario files (.toml)", source=str(folder))
    return specs


def cmd_evaluate(args: argparse.Namespace) -> int:
    import os
    import time

    from usv_guidance.eval.report import rows_of, summary, table, write
    from usv_guidance.eval.runner import run_suite

    specs = suite_specs(args)
    named = ("paper", "imazu", "random", "real-water", "trafficgen")
    out = args.out or Path("eval_out") / (args.suite if args.suite in named else Path(args.suite).name)
    workers = args.workers or os.cpu_count() or 1
    plot_dir = None
    if not args.no_plots:
        plot_dir = out / "scenarios"
        plot_dir.mkdir(parents=True, exist_ok=True)
    where = f"the Dask cluster at {args.scheduler}" if args.scheduler else f"{workers} worker process(es)"
    print(f"evaluating {counted(len(specs), 'scenario')} of {args.suite} on {where}", file=sys.stderr)
    t0 = time.monotonic()
    try:
        from tqdm import tqdm

        bar = tqdm(total=len(specs), unit="run", file=sys.stderr, disable=None)
        results = run_suite(specs, planner=args.planner, workers=workers, scheduler=args.scheduler,
                            plot_dir=str(plot_dir) if plot_dir else None,
                            progress=lambda done, total: bar.update(1))
        bar.close()
    except OSError as exc:
        raise UsvGuidanceError(f"cannot reach the scheduler: {exc}", source=args.scheduler) from exc
    wall = time.monotonic() - t0
    rows = rows_of(results)
    s = summary(rows)
    s["wall_time_s"] = round(wall, 3)
    text = table(rows, s)
    print(text)
    print(f"collision rate {s['collision_rate']:.3f}; wall time {wall:.1f} s")
    if args.markdown:
        shown = " ".join(["usv-guidance", *args.argv])
        args.markdown.parent.mkdir(parents=True, exist_ok=True)
        args.markdown.write_text(f"`{shown}`\n\n```text\n{text}\n```\n")
        print(f"wrote {args.markdown}")
    written = write(out, results, s)
    print(f"wrote {', '.join(str(p) for p in written)}")
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    from usv_guidance.demo import run_demo

    speedup = args.speedup if args.speedup is not None else (
        30.0 if args.chart is not None else 40.0 if args.lockstep else 10.0)
    if not speedup > 0:
        raise UsvGuidanceError("--speedup must be positive")
    if args.chart is not None and args.scenario is not None:
        raise UsvGuidanceError("give --chart or --scenario, not both (a scenario may have a [chart] of its own)")
    s = run_demo(args.out_dir, speedup=speedup, scenario=args.scenario, ais_nmea=args.ais_nmea,
                 lockstep=args.lockstep, chart=args.chart, signing=not args.no_signing, radar=args.radar)
    print(f"ended: {s['ended_because']} after {s['t_end_s']:.0f} s simulated; "
          f"{'ARRIVED' if s['arrived'] else 'NOT arrived'} ({s['distance_to_goal_m']:.0f} m from the last waypoint)"
          f"{'; GROUNDED' if s['grounded'] else ''}")
    for ship in s["ships"]:
        ok = "ok" if ship["min_separation_m"] >= s["safe_distance_m"] else "UNDER THE SAFE DISTANCE"
        print(f"  closest approach to {ship['name']} ({ship['mmsi']}): {ship['min_separation_m']:.0f} m "
              f"at {ship['t_s']:.0f} s ({ok}, safe {s['safe_distance_m']:g} m)")
    for e in s["encounters"]:
        print(f"  t={e['t_s']:>5.0f} s  {e['text']}")
    print(f"wrote {s.get('plot', '(no plot)')}, " + (f"{s['chart_plot']}, " if s.get("chart_plot") else "") + s["tlog"]
          + (f", {s['mcap']} (open it in Foxglove with docs/foxglove_layout.json)" if s.get("mcap") else ""))
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = create_parser()
    args = parser.parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)   # the command as given (a --markdown table says it)
    default_level = logging.INFO if args.command == "run" else logging.WARNING
    level = [default_level, logging.INFO, logging.DEBUG][min(args.verbose, 2)]
    logging.basicConfig(level=min(level, default_level), format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    try:
        return args.handler(args)
    except UsvGuidanceError as exc:
        print(f"usv-guidance: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # e.g. an output folder we may not write
        print(f"usv-guidance: error: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
