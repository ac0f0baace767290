"""usv-sitl: the built-in SITL autopilot and traffic, over UDP, in scaled real time.

    usv-sitl --scenario FILE.toml --out udpout:127.0.0.1:14550 [--out URL ...] [--speedup K] [--seed N]

The scenario's vessel with ``guidance = "mavlink"`` is the boat; every other
vessel is traffic, reported as AIS_VESSEL. Each ``--out`` gets the full stream
and may send commands back. ``--record FILE.json`` writes the true tracks, what
was said and the mission events when the SITL stops (SIGINT/SIGTERM or
``--max-time-s``), for plots and for tests. Its links are signed (MAVLink 2) with
``--signing-key FILE``, or by default with ``usv-sitl.key`` in the current directory,
made with a fresh passphrase when it is not there; ``--no-signing`` opens them.
"""

from __future__ import annotations

import argparse
import json
import logging
import select
import signal
import socket
import sys
import time
from pathlib import Path

import numpy as np

from usv_guidance.link.endpoints import FORMS, LinkError, parse_endpoint
from usv_guidance.link import signing
from usv_guidance.link.mav import MODE_GUIDED, LinkSequencer, encoder, mavlink
from usv_guidance.link.transport import UdpTransport
from usv_guidance.errors import ScenarioError, UsvGuidanceError
from usv_guidance.geo import LocalFrame
from usv_guidance.kinematics import VesselLimits
from usv_guidance.messages import Target
from usv_guidance.scenario import load_scenario
from sitl_bridge.autopilot import Autopilot
from sitl_bridge.params import ParamTable, rover_table
from sitl_bridge.record import Thinned
from sitl_bridge.traffic import RADAR_RANGE_M, Traffic

log = logging.getLogger("sitl_bridge")

# the key signed with unless told otherwise (issue 31: where both ends are ours, signed by default)
DEFAULT_KEY_FILE = Path("usv-sitl.key")
PHYSICS_DT_S = 0.1


class Sitl:
    """The whole simulated world: the boat's autopilot and the traffic, in simulated time."""

    def __init__(self, scenario_path: str | Path, seed: int = 0, position_noise_m: float = 3.0,
                 params_path: Path | None = None, chart=None) -> None:
        """``chart``: a ``ChartSpec`` for a scenario without a [chart] of its own (``--chart``)."""
        scn = load_scenario(scenario_path)
        if chart is not None:
            scn = with_chart(scn, chart)
        self.boat_spec = scn.sitl_boat()
        self.scenario = scn
        self.frame = LocalFrame(*scn.grid.geo_origin)
        self.grid = scn.grid.build()
        # where she grounds: the chart's no-water cells themselves (the margin is the planners')
        self.hard = self.grid if scn.grid.chart is None else scn.grid.build_hard()
        b = self.boat_spec
        # the parameters: the scenario's boat gives the defaults, a --params file what was saved
        params = ParamTable(rover_table(b.speed_mps, b.max_turn_rate_deg_s, b.max_accel_mps2), params_path)
        sysid = int(params["SYSID_THISMAV"])
        self.mav = encoder(sysid, 1)
        self.autopilot = Autopilot(self.frame, b.start_m, b.heading_deg, b.speed_mps,
                                   VesselLimits(b.max_turn_rate_deg_s, b.max_accel_mps2), self.mav, route_m=b.route_m,
                                   system_id=sysid, params=params, epoch_unix_s=time.time())
        self.traffic = Traffic(scn, self.grid, np.random.default_rng(seed), self.frame, position_noise_m)
        self.t_s = 0.0
        self.send_ais_vessel = True
        self.nmea_out = False
        self.nmea_lines: list[str] = []
        self.radar_out = False            # --radar-out: the traffic as a radar's ARPA sees it (TTM, or TLL)
        self.radar_tll = False
        self.radar_range_m = RADAR_RANGE_M
        self.radar_lines: list[str] = []
        self.boat_track: list = Thinned()
        self.grounded = False
        # --lockstep: the traffic waits (at its start, sending no AIS) until a companion steers,
        # so its meeting with the boat does not hang on how fast the companion engaged
        self.traffic_waits = False
        self.traffic_t_s = 0.0

    def boat_target(self) -> Target:
        s = self.autopilot.state
        return Target(self.boat_spec.name, s.east_m, s.north_m, s.heading_deg, s.speed_mps, self.boat_spec.mmsi)

    @property
    def run_time_s(self) -> float:
        """The time ``--max-time-s`` limits: the traffic's (the scenario's), or the SITL's own while
        the traffic waits for a companion to steer (``--lockstep``) -- the scenario begins then,
        and the time the companion took to engage (longer on a busy machine: 196 s against 108 s
        idle) is not taken from its run. Without lockstep the two clocks are one."""
        return self.t_s if self.traffic_waits else self.traffic_t_s

    def companion_steers(self) -> bool:
        """Armed in GUIDED, with a companion's setpoint heard."""
        ap = self.autopilot
        return ap.mode == MODE_GUIDED and ap.armed and ap.setpoints > 0

    def advance(self) -> list:
        """One physics step of ``PHYSICS_DT_S``; returns what the autopilot sends."""
        out = self.autopilot.step(self.t_s, PHYSICS_DT_S)
        if self.traffic_waits and self.companion_steers():
            self.traffic_waits = False
            log.info("lockstep: a companion steers at %.1f s: the traffic starts", self.t_s)
        traffic_moves = not self.traffic_waits
        if traffic_moves:
            self.traffic.step(self.traffic_t_s, PHYSICS_DT_S, self.boat_target())
            self.traffic_t_s += PHYSICS_DT_S
        self.t_s += PHYSICS_DT_S
        s = self.autopilot.state
        if not self.grounded and bool(self.hard.is_occupied(s.east_m, s.north_m)):
            self.grounded = True
            self.autopilot.say("GROUNDED", mavlink.MAV_SEVERITY_CRITICAL)
        if int(round(self.t_s / PHYSICS_DT_S)) % 5 == 0:  # record at 2 Hz
            self.boat_track.append([round(self.t_s, 3), round(s.east_m, 3), round(s.north_m, 3),
                                    round(s.heading_deg, 2), round(s.speed_mps, 3)])
            self.traffic.record(self.t_s)
        out.extend(self.autopilot.telemetry(self.t_s))
        for ship, lat, lon in (self.traffic.due(self.traffic_t_s) if traffic_moves else ()):
            if self.send_ais_vessel:
                out.append((None, self.traffic.ais_vessel(ship, self.mav, lat, lon)))
            if self.nmea_out:
                self.nmea_lines.extend(self.traffic.nmea(ship, lat, lon))
        if self.radar_out and traffic_moves:
            self.radar_lines.extend(self.traffic.radar(self.traffic_t_s, self.autopilot.epoch_unix_s + self.t_s,
                                                       self.boat_target(), self.radar_range_m, self.radar_tll))
        out.extend(self.autopilot.poll_upload(self.t_s))
        return out

    def record(self) -> dict:
        ap = self.autopilot
        scn = self.scenario
        vessels = [{"name": self.boat_spec.name, "guidance": "mavlink", "mmsi": self.boat_spec.mmsi,
                    "start_m": list(self.boat_spec.start_m), "route_m": [list(w) for w in self.boat_spec.route_m],
                    "track": self.boat_track, "grounded": self.grounded}]
        for ship in self.traffic.ships:
            vessels.append({"name": ship.spec.name, "guidance": ship.spec.guidance, "mmsi": ship.spec.mmsi,
                            "start_m": list(ship.spec.start_m), "route_m": [list(w) for w in ship.spec.route_m],
                            "track": ship.track})
        return {"scenario": scn.name, "source": scn.source, "geo_origin": list(scn.grid.geo_origin),
                "safe_distance_m": scn.safe_distance_m, "t_end_s": round(self.t_s, 3),
                "mission": [[it.seq, it.command, it.x / 1e7, it.y / 1e7] for it in ap.mission],
                "reached": ap.reached, "modes": ap.mode_log, "autopilot_said": ap.statustexts,
                "received_texts": ap.received_texts, "guided_setpoints": ap.setpoints, "guided_setpoint_times_s": ap.setpoint_times_s,
                "armed": ap.armed, "vessels": vessels}


def create_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="usv-sitl", description=__doc__.splitlines()[0],
                                epilog=f"Connection strings: {FORMS}.")
    p.add_argument("--scenario", required=True, type=Path, help="scenario file (.toml) with a guidance = \"mavlink\" vessel")
    p.add_argument("--out", action="append", required=True, metavar="URL",
                   help="where to send the stream, e.g. udpout:127.0.0.1:14550 (repeatable)")
    p.add_argument("--speedup", type=float, default=1.0, help="simulated seconds per wall second (default 1)")
    p.add_argument("--seed", type=int, default=0, help="seed of the AIS timing and noise (default 0)")
    p.add_argument("--ais-noise-m", type=float, default=3.0, help="AIS position noise, 1 sigma (default 3 m)")
    p.add_argument("--ais-nmea", action="append", default=[], metavar="URL",
                   help="also send the traffic as NMEA !AIVDM sentences over UDP, e.g. udpout:127.0.0.1:10110 "
                   "(repeatable; OpenCPN and usv-guidance run --ais take them)")
    p.add_argument("--no-ais-vessel", action="store_true", help="do not send traffic as MAVLink AIS_VESSEL")
    p.add_argument("--radar-out", action="append", default=[], metavar="URL",
                   help="also send every vessel within --radar-range-m, AIS or not (a vessel without an mmsi "
                   "carries none), as a radar's ARPA targets: NMEA $RATTM every 2.5 s over UDP, e.g. "
                   "udpout:127.0.0.1:10111 (repeatable; usv-guidance run --radar takes them)")
    p.add_argument("--radar-range-m", type=float, default=RADAR_RANGE_M,
                   help=f"how far the radar tracks (default {RADAR_RANGE_M:.0f} m, 12 NM: IMO's least)")
    p.add_argument("--radar-tll", action="store_true",
                   help="send $RATLL (latitude and longitude, no course or speed) instead of $RATTM")
    p.add_argument("--max-time-s", type=float, default=None,
                   help="stop after this much simulated time (with --lockstep: of the scenario's time, which "
                        "begins when a companion steers)")
    p.add_argument("--record", type=Path, metavar="FILE.json", help="write true tracks and events when stopping")
    p.add_argument("--params", type=Path, metavar="FILE.parm",
                   help="parameter file (NAME VALUE lines): loaded at start if it exists, saved on every PARAM_SET")
    keys = p.add_mutually_exclusive_group()
    keys.add_argument("--signing-key", type=Path, metavar="FILE",
                      help="MAVLink 2 signing, as ArduPilot with a key set: sign every frame and accept only frames "
                           "signed with this key (64 hex digits, or a passphrase as MAVProxy's 'signing setup'). "
                           f"Default: {DEFAULT_KEY_FILE} in the current directory, made with a fresh passphrase "
                           "if it is not there")
    keys.add_argument("--no-signing", action="store_true",
                      help="an open link, as a bare ArduPilot: frames unsigned, and anyone on the links is obeyed")
    p.add_argument("--lockstep", action="store_true",
                   help="reproducible runs (the tests): the traffic waits at its start until a companion "
                        "steers in GUIDED, and from then on simulated time waits after each GLOBAL_POSITION_INT "
                        "for the companion's next setpoint, so a busy machine delays the run instead of changing it")
    p.add_argument("--lockstep-timeout-s", type=float, default=2.0, metavar="S",
                   help="--lockstep: wall seconds to wait for a setpoint before time goes on (default 2: a "
                        "companion that stopped still trips the guided timeout)")
    p.add_argument("--chart", nargs="+", type=Path, default=[], metavar="CELL.000",
                   help="S-57 cells for a scenario without a [chart]: she grounds where they are too shallow for "
                        "--draft-m, on land and on hazards")
    p.add_argument("--draft-m", type=float, help="her draft with --chart, metres")
    p.add_argument("-v", "--verbose", action="count", default=0)
    return p


def _udpout_targets(urls: list[str], flag: str) -> list[tuple[str, int]]:
    """Where NMEA goes out (``--ais-nmea``, ``--radar-out``): (host, port) of each udpout:HOST:PORT."""
    targets = []
    for url in urls:
        ep = parse_endpoint(url)
        if ep.kind != "udpout":
            raise LinkError(f"{url}: NMEA goes out as udpout:HOST:PORT", field=flag)
        targets.append((ep.host, ep.port))
    return targets


def signing_key(path: Path | None) -> bytes:
    """The key the SITL signs with. A file given is read (missing: refused, so that a typo never
    makes a fresh key nobody else holds). None: ``DEFAULT_KEY_FILE`` in the current directory,
    read if it is there -- so a restarted SITL keeps the key the daemon was started with, as an
    autopilot keeps its key in its storage -- and otherwise made with a fresh passphrase. Either
    way the log says where it is and how the daemon and MAVProxy join."""
    if path is not None:
        return signing.load_key(path)
    path = DEFAULT_KEY_FILE.resolve()
    if path.exists():
        key, how = signing.load_key(path), "kept from an earlier start"
    else:
        try:
            key, how = signing.new_key_file(path), "made now, a fresh passphrase"
        except OSError as exc:
            raise LinkError(f"cannot write the signing key: {exc.strerror} (give --signing-key FILE, or "
                            "--no-signing)", source=str(path)) from None
    log.warning("MAVLink signed with the key in %s (%s): start the daemon with --signing-key %s, and "
                "MAVProxy with 'signing key' and the file's line; --no-signing for an open link", path, how, path)
    return key


def with_chart(scn, chart):
    """The scenario with ``chart`` (a ``ChartSpec``) as its grid's chart; its grid must have a
    geodetic origin and overlap a cell."""
    import dataclasses

    if scn.grid.geo_origin is None:
        raise ScenarioError("--chart needs grid.geo_origin in the scenario", source=scn.source, field="grid.geo_origin")
    grid = dataclasses.replace(scn.grid, chart=chart)
    lo = grid.origin_m
    hi = (lo[0] + grid.width * grid.cell_size_m, lo[1] + grid.height * grid.cell_size_m)
    if not chart.store(grid.geo_origin).covers_m(lo, hi):
        raise ScenarioError("no cell of the chart overlaps the scenario's grid", source=scn.source, field="--chart")
    return dataclasses.replace(scn, grid=grid)


def main(argv: list[str] | None = None) -> int:
    args = create_parser().parse_args(argv)
    logging.basicConfig(level=[logging.WARNING, logging.INFO, logging.DEBUG][min(args.verbose, 2)],
                        format="%(levelname)s sitl: %(message)s")
    try:
        if not args.speedup > 0:
            raise UsvGuidanceError("--speedup must be positive")
        chart = None
        if args.chart:
            from usv_guidance.charts.scenario_chart import ChartSpec

            if args.draft_m is None:
                raise UsvGuidanceError("--chart needs --draft-m (her draft in metres)")
            chart = ChartSpec(tuple(str(p.resolve()) for p in args.chart), args.draft_m)
            chart.features()     # a bad cell is said here, in one line
        sitl = Sitl(args.scenario, args.seed, args.ais_noise_m, args.params, chart)
        endpoints = [parse_endpoint(u) for u in args.out]
        nmea_targets = _udpout_targets(args.ais_nmea, "--ais-nmea")
        sitl.nmea_out = bool(nmea_targets)
        radar_targets = _udpout_targets(args.radar_out, "--radar-out")
        if not args.radar_range_m > 0:
            raise UsvGuidanceError(f"must be positive, not {args.radar_range_m:g}", field="--radar-range-m")
        sitl.radar_out, sitl.radar_tll, sitl.radar_range_m = bool(radar_targets), args.radar_tll, args.radar_range_m
        for ship in sitl.traffic.ships:
            if ship.spec.mmsi is None:
                log.warning("%s has no mmsi: she sends no AIS, %s", ship.spec.name,
                            "and only the radar (--radar-out) shows her" if radar_targets else
                            "and without --radar-out nothing tells a companion of her")
        sitl.send_ais_vessel = not args.no_ais_vessel
        sitl.traffic_waits = args.lockstep
        key = None if args.no_signing else signing_key(args.signing_key)
        if key is not None:
            signing.enable(sitl.mav, key, sign_outgoing=True)
        else:      # as a real autopilot without a key: said, so that nobody takes it for a signed one
            log.warning("MAVLink unauthenticated (--no-signing): anyone on these links is obeyed")
        links = []
        for ep in endpoints:
            if ep.kind not in ("udpin", "udpout"):
                raise LinkError(f"{ep}: the SITL speaks UDP only", field="--out")
            links.append(UdpTransport(ep, key))
    except UsvGuidanceError as exc:
        print(f"usv-sitl: error: {exc}", file=sys.stderr)
        return 2
    stop = {"now": False}

    def on_signal(*_):
        stop["now"] = True

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    log.info("SITL up: %s, speedup %g, outputs %s", sitl.scenario.name, args.speedup, ", ".join(args.out))
    wall0 = time.monotonic()
    mav = sitl.mav
    sequencer = LinkSequencer(len(links))
    nmea_sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM) if nmea_targets or radar_targets else None

    def send_nmea():
        for lines, targets in ((sitl.nmea_lines, nmea_targets), (sitl.radar_lines, radar_targets)):
            if nmea_sock is None or not lines:
                continue
            data = ("\r\n".join(lines) + "\r\n").encode("ascii")
            lines.clear()
            for addr in targets:
                try:
                    nmea_sock.sendto(data, addr)
                except OSError:
                    pass

    def send(pairs, skip=None, forwarded=False):
        for link, msg in pairs:
            for i, tr in enumerate(links):
                if (link is None and i != skip) or link == i:
                    # a routed message keeps its sender's bytes; our own are numbered per link
                    tr.send(bytes(msg.get_msgbuf()) if forwarded else sequencer.pack(mav, msg, i))

    def receive():
        for i, tr in enumerate(links):
            for msg in tr.recv():
                replies = sitl.autopilot.handle(msg, i, sitl.t_s)
                # a routed message (e.g. a companion's STATUSTEXT) goes to the other links only
                for link, m in replies:
                    if m is msg:
                        send([(link, m)], skip=i, forwarded=True)
                    else:
                        send([(link, m)])

    def lockstep_due(sent) -> bool:
        """A position went out while a companion steers: its answer is awaited."""
        return sitl.companion_steers() and any(m.get_type() == "GLOBAL_POSITION_INT" for _, m in sent)

    def wait_for_setpoint(timeout_s: float) -> float:
        """Read the links until the next guided setpoint (or ``timeout_s``); the wall time waited."""
        t0 = time.monotonic()
        n0 = sitl.autopilot.setpoints
        while sitl.autopilot.setpoints == n0 and not stop["now"]:
            left = timeout_s - (time.monotonic() - t0)
            if left <= 0:
                break
            select.select([tr.fileno() for tr in links], [], [], min(left, 0.01))
            receive()
        return time.monotonic() - t0

    try:
        while not stop["now"]:
            if args.max_time_s is not None and sitl.run_time_s >= args.max_time_s:
                break
            target_t = (time.monotonic() - wall0) * args.speedup
            steps = 0
            # catching up after a stall, the inputs are read between physics steps, so that a
            # setpoint sent in time is never missed (and the guided timeout never fires falsely)
            while True:
                receive()
                if not (sitl.t_s + PHYSICS_DT_S <= target_t and steps < 200):
                    break
                sent = sitl.advance()
                send(sent)
                send_nmea()
                steps += 1
                if args.lockstep and lockstep_due(sent):
                    waited = wait_for_setpoint(args.lockstep_timeout_s)
                    wall0 += waited          # the wait is not simulated time: no catching up after it
                    target_t = (time.monotonic() - wall0) * args.speedup
            wait = max(0.0, (sitl.t_s + PHYSICS_DT_S - target_t) / args.speedup)
            select.select([tr.fileno() for tr in links], [], [], min(wait, 0.01))
    finally:
        for tr in links:
            tr.close()
        if args.record:
            args.record.parent.mkdir(parents=True, exist_ok=True)
            args.record.write_text(json.dumps(sitl.record(), allow_nan=False))
            log.info("wrote %s", args.record)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
