"""The guidance daemon's logic: MAVLink messages in, MAVLink messages out, no sockets.

``on_message(msg, link, wall_s)`` takes every message from every link;
``tick(wall_s)`` returns what to send now as ``(link, message)`` pairs. The wall
clock (monotonic seconds) is passed in, never read, so tests drive it by hand.
The daemon's own clock is the autopilot's (``links.AutopilotClock``).

What it does each control period (``rate_hz``, in autopilot time):

0. who has the boat (``authority``): it steers only while the autopilot is armed in
   GUIDED and nobody has taken the boat since; an operator's mode change or disarm
   makes it stand by (no setpoints, one STATUSTEXT) until GUIDED is selected again;
1. with no fresh GLOBAL_POSITION_INT, or nothing at all from the autopilot, for
   ``failsafe_s`` (3 s): a zero-speed setpoint and a STATUSTEXT saying why; it resumes
   when positions return;
2. otherwise own ship (projected into the mission's local frame) + the tracked,
   predicted AIS targets -> ``Guidance.step`` -> a velocity + yaw setpoint to the
   autopilot it found by heartbeat, on the active link only;
3. a STATUSTEXT for each encounter that starts or ends ("head-on with
   257000001: alter to starboard"), and one log line per decision at debug level.

It never dies on a message: anything that cannot be used is counted by reason
(``counters``) and ignored.
"""

from __future__ import annotations

import logging
import math
from collections import Counter
import dataclasses
from dataclasses import dataclass

from usv_guidance.daemon import inbound, outbound
from usv_guidance.daemon.authority import Authority, State
from usv_guidance.daemon.autopilot_params import AutopilotParams
from usv_guidance.daemon.guidance_setup import MissionRefused, build_guidance
from usv_guidance.daemon.links import AutopilotLink
from usv_guidance.daemon.mission_client import MissionSpec
from usv_guidance.daemon.mission_source import MissionSource
from usv_guidance.daemon.outbox import Outbox
from usv_guidance.daemon.own_fix import OwnFix
from usv_guidance.daemon.progress import Pace, Progress
from usv_guidance.daemon.traffic import TrafficPicture
from usv_guidance.daemon.watchers import BackOut, Delay, Failsafe, Stopped
from usv_guidance.daemon.water import WaterWatch
from usv_guidance.wording import decision_text, encounter_text
from usv_guidance.guidance import Guidance, Snapshot
from usv_guidance.link import signing
from usv_guidance.link.mav import MODE_GUIDED, MODE_HOLD, MODE_NAMES, encoder, mavlink
from usv_guidance.encounters import EncounterParams
from usv_guidance.kinematics import SMALL_BOAT
from usv_guidance.messages import OwnShip
from usv_guidance.planners.base import PlannerConfig
from usv_guidance.tracking import TrackerParams

log = logging.getLogger("usv_guidance.daemon")


# The planner's parameters for a real boat of a few metres: the safe distance 50 m (the
# paper's m, at harbour scale), the hull ``kinematics.SMALL_BOAT`` (20 deg/s, 0.5 m/s^2);
# Table 2 and the rest as ``PlannerConfig`` states them. The simulator's own defaults are the
# paper's (``PlannerConfig()``: m 3 m, a 1 m/s model boat turning 90 deg/s); the daemon's
# step and command latency are its control period (``guidance_setup``).
BOAT_PLANNER = PlannerConfig(encounters=EncounterParams(safe_distance_m=50.0), limits=SMALL_BOAT)

# the flat keys of a daemon.toml (and the flags) that set the planner's: key -> (part, field)
PLANNER_KEYS = {
    "safe_distance_m": ("encounters", "safe_distance_m"), "lookahead_s": ("encounters", "lookahead_s"),
    "max_turn_rate_deg_s": ("limits", "max_turn_rate_deg_s"), "max_accel_mps2": ("limits", "max_accel_mps2"),
    "xi": ("fields", "xi"), "eta": ("fields", "eta"), "rho0_cells": ("fields", "rho0_cells"),
    "escape": (None, "escape"),
}


@dataclass(frozen=True)
class DaemonConfig:
    """Daemon parameters; defaults sized for a real boat of a few metres. ``planner`` holds the
    planner's (``BOAT_PLANNER``); ``DaemonConfig.of`` takes them as the flat keys of a
    daemon.toml (``PLANNER_KEYS``)."""

    planner: PlannerConfig = BOAT_PLANNER
    planner_name: str = "lsda-apf"      # the planners' registry name (``planners.make_planner``)
    rate_hz: float = 2.0                # control rate, autopilot time
    cruise_speed_mps: float = 2.0       # when the mission sets no speed
    cell_size_m: float | None = None    # default: the mission's extent / 200, at least 2 m
    margin_m: float = 300.0             # water around the mission on the grid
    failsafe_s: float = 3.0             # no position this long -> stop
    failover_s: float = 2.0             # primary heartbeats silent this long -> backup link
    arm: bool = False                   # arm and select GUIDED ourselves, once, at start (daemon.authority)
    track_timeout_s: float = TrackerParams.timeout_s   # 1.2 x AIS's longest interval (tracking)
    fence_margin_m: float | None = None  # water kept from mission fences; default: the safe distance
    system_id: int | None = None        # the vehicle's MAVLink system id (its SYSID_THISMAV): the only
                                        # autopilot we serve, and ours; None: the first surface boat heard
    stopped_warn_s: float = 60.0        # the planner at zero speed (no hold asked) this long -> a STATUSTEXT
    max_link_delay_s: float = 2.5       # one-way link delay (TIMESYNC) above which she slows; twice it: holds
    signing_key_file: str | None = None  # MAVLink 2 signing (link.signing): sign ours, accept only signed frames
    chart_margin_m: float | None = None  # water kept from charted dangers; default: her turning radius, >= a cell
    open_water: bool = False            # the operator says the water is open: --arm sails with no chart, no fence
    blind_warn_s: float = 60.0          # with no chart and no fence, say so this often

    def __post_init__(self) -> None:
        if not (self.rate_hz > 0 and self.cruise_speed_mps > 0
                and self.failsafe_s > 0 and self.failover_s > 0 and self.stopped_warn_s > 0
                and self.max_link_delay_s > 0):
            raise ValueError("rate, cruise speed and timeouts must be positive")
        if self.system_id is not None and not (isinstance(self.system_id, int) and 1 <= self.system_id <= 255):
            raise ValueError(f"system_id must be an integer 1..255, not {self.system_id!r}")

    @classmethod
    def of(cls, **keys) -> DaemonConfig:
        """A configuration from flat keys: the daemon's own fields, and the planner's by
        ``PLANNER_KEYS`` (a ``ValueError`` names what is wrong)."""
        parts: dict = {}
        own = {}
        for key, value in keys.items():
            if key in PLANNER_KEYS:
                part, name = PLANNER_KEYS[key]
                parts.setdefault(part, {})[name] = value
            else:
                own[key] = value
        planner = own.pop("planner", BOAT_PLANNER)
        for part, values in parts.items():
            if part is not None:
                planner = dataclasses.replace(planner, **{part: dataclasses.replace(getattr(planner, part), **values)})
        planner = dataclasses.replace(planner, **parts.get(None, {}))
        return cls(planner=planner, **own)

    # the planner's figures the daemon itself reads
    safe_distance_m = property(lambda self: self.planner.encounters.safe_distance_m)
    max_turn_rate_deg_s = property(lambda self: self.planner.limits.max_turn_rate_deg_s)


class Watch:
    """The daemon's watchers (``watchers``), one of each."""

    def __init__(self, cfg: DaemonConfig, counters: Counter) -> None:
        self.failsafe = Failsafe(cfg.failsafe_s)
        self.stopped = Stopped(cfg.stopped_warn_s, counters)
        self.back_out = BackOut(counters)
        self.delay = Delay(cfg.max_link_delay_s)


class GuidanceDaemon:
    def __init__(self, config: DaemonConfig | None = None, n_links: int = 1, mission: MissionSpec | None = None,
                 chart=None):
        """``chart``: the nautical chart's features for her draft (``charts.rules.ChartFeatures``),
        the static world of every mission downloaded from the autopilot (a mission file's chart
        is already in its grid)."""
        self.config = cfg = config or DaemonConfig()
        self.water = WaterWatch(chart is not None, cfg.open_water, cfg.blind_warn_s)
        # a companion shares its vehicle's system id, from the first packet it sends
        # until an autopilot is pinned (``system_id`` None) the daemon speaks as system 1
        self.mav = encoder(cfg.system_id or 1, mavlink.MAV_COMP_ID_ONBOARD_COMPUTER)
        key = signing.load_key(cfg.signing_key_file) if cfg.signing_key_file is not None else None
        if key is not None:
            signing.enable(self.mav, key, sign_outgoing=True)
        self.counters: Counter = Counter()
        self.out = Outbox(self.mav)
        self.link = AutopilotLink(cfg.system_id, n_links, cfg.failover_s, self.counters, self.say,
                                  on_pin=self._speak_as)
        self.traffic = TrafficPicture(cfg.track_timeout_s, self.counters, cfg.safe_distance_m, announce=self.say)
        self.missions = MissionSource(mission, cfg.cruise_speed_mps, chart)
        self.params = AutopilotParams()
        self.guidance: Guidance | None = None
        self.own = OwnFix(cfg.cruise_speed_mps)
        self.watch = Watch(cfg, self.counters)
        self.progress = Progress()
        self.pace = Pace(cfg.rate_hz)
        self.authority = Authority(cfg.arm)

    # the parts, by the names the daemon has always had for them
    autopilot = property(lambda self: self.link.autopilot)
    clock = property(lambda self: self.link.clock)
    links = property(lambda self: self.link.links)
    tracker = property(lambda self: self.traffic.tracker)
    ais = property(lambda self: self.traffic.ais)
    frame = property(lambda self: self.traffic.frame)
    mission = property(lambda self: self.missions.mission)
    chart = property(lambda self: self.missions.chart)
    fix = property(lambda self: self.own.fix)
    delay = property(lambda self: self.watch.delay.link)
    failsafe_active = property(lambda self: self.watch.failsafe.active)
    statustexts = property(lambda self: self.out.statustexts)
    setpoints_sent = property(lambda self: self.out.setpoints_sent)
    last_mode = property(lambda self: self.progress.last_mode)
    view = property(lambda self: self.out.view)     # run --foxglove/--mcap: a DaemonView, or None

    @property
    def signing_key(self) -> bytes | None:
        """The MAVLink 2 signing key (``link.signing``) the daemon signs with, None without."""
        return self.mav.signing.secret_key if self.mav.signing.sign_outgoing else None

    @property
    def last_setpoint(self) -> tuple[float, float] | None:
        """(heading_deg, speed_mps) of the last setpoint sent."""
        return self.out.last_setpoint

    @property
    def finished(self) -> bool:
        """The mission is complete (``authority`` is in its final state)."""
        return self.authority.state is State.FINISHED

    def _speak_as(self, system: int) -> None:
        """The autopilot is pinned: the daemon is a component of its system from now on."""
        self.mav.srcSystem = system

    # --- input ------------------------------------------------------------------
    def on_message(self, msg, link: int, wall_s: float) -> None:
        try:
            self._dispatch(msg, link, wall_s)
        except inbound.Rejected as r:
            self.counters[f"{msg.get_type()}:{r.reason}"] += 1
        except Exception:  # a bug or a message we cannot read: count it, keep steering
            self.counters["handler-error"] += 1
            log.debug("handler error on %s", getattr(msg, "get_type", lambda: "?")(), exc_info=True)

    def _dispatch(self, msg, link: int, wall_s: float) -> None:
        """Any link, any sender: the checks every message passes (signature, who sent it, the
        autopilot's clock), then the handler of its type (``_HANDLERS``)."""
        kind = msg.get_type()
        if kind == "BAD_DATA":
            self.counters["unsigned-or-bad-signature" if signing.is_signature_reject(msg) else "bad-data"] += 1
            return
        if kind == "PING":
            self._answer_ping(msg)
            return
        if kind == "HEARTBEAT":
            beat = inbound.autopilot_beat(msg)
            if beat is not None:
                found_before = self.link.autopilot is not None
                self.link.on_heartbeat(beat, link, wall_s)
                if not found_before and self.link.autopilot is not None and self.signing_key is None:
                    # the first thing the ground station hears of us: this link believes anyone on it
                    self.say("link unauthenticated (no --signing-key): anyone on it is heard; sign it, see "
                             "docs/daemon.md", "warning")
            return
        if not self.link.from_autopilot(msg):
            self.counters["not-from-autopilot"] += 1
            return
        clock = self.link.observe_time(msg, wall_s)
        if clock == "jump":
            self.counters["time_boot_ms:implausible-jump"] += 1
            if self.counters["time_boot_ms:implausible-jump"] in (1, 10, 100, 1000):
                log.warning("%s with time_boot_ms %d is further ahead than the autopilot's clock can have run "
                            "(%.1f s): dropped (%d so far)", kind, msg.time_boot_ms, self.clock.now_s(wall_s),
                            self.counters["time_boot_ms:implausible-jump"])
            return
        self.links.heard(link, self.clock.now_s(wall_s))   # liveness: any message counts, not only the heartbeat
        if clock == "reboot":
            self._on_autopilot_restart(msg)
        elif clock == "back":
            self._on_clock_pulled_ahead(msg)
        handler = self._HANDLERS.get(kind)
        if handler is not None:
            handler(self, msg, wall_s)

    def _on_autopilot_restart(self, msg) -> None:
        self.counters["autopilot-reboot"] += 1
        log.warning("the autopilot restarted (time_boot_ms went back to %.1f s): the daemon's clock runs on "
                    "across it; the last fix is dropped", msg.time_boot_ms / 1000.0)
        self.own.reset()
        self.traffic.fusion.own.clear()   # her positions before the restart, and its UTC, are not this clock's
        self.traffic.utc_minus_local_s = None
        self.missions.recheck()          # it may have come back with another mission
        self.progress.retell = True      # and it forgot the item it was told we sail for
        # a restarted autopilot comes back disarmed, in its initial mode: the daemon never
        # re-engages on its own (--arm arms once, at start); the operator arms and selects GUIDED
        step = self.authority.rebooted()
        self.say(step.say, step.severity)

    def _on_clock_pulled_ahead(self, msg) -> None:
        """Frames stamped ahead of the autopilot's time had pulled the clock ahead (a spoofer's:
        ``AutopilotClock``, "back"): the clock is the autopilot's again, and any own fix stamped
        ahead of this frame is withdrawn, so the genuine fixes are not refused as old."""
        key = "time_boot_ms:pulled-ahead"
        self.counters[key] += 1
        withdrawn = self.own.withdraw_after(msg.time_boot_ms)
        if self.counters[key] in (1, 10, 100, 1000):
            self.say(f"frames stamped ahead of the autopilot's time ({self.counters[key]} so far, "
                     f"{withdrawn} position{'s' if withdrawn != 1 else ''} withdrawn): not a reboot, "
                     "the clock follows the autopilot again", "warning")

    def _on_position(self, msg, wall_s: float) -> None:
        fix = inbound.own_fix(msg)
        local_s = self.clock.local_s(fix.time_boot_ms)
        verdict = self.own.on_fix(fix, local_s)
        if verdict in ("ok", "confirmed") and self.frame is not None:   # where a radar measures from
            e, n = self.frame.geodetic2enu(fix.lat_deg, fix.lon_deg)
            self.traffic.on_own(local_s, e, n, self.own.heading_deg, msg.vy / 100.0, msg.vx / 100.0)
        if verdict == "duplicate":
            self.counters["GLOBAL_POSITION_INT:duplicate"] += 1
        elif verdict == "jump":
            self.counters["GLOBAL_POSITION_INT:implausible-jump"] += 1
            if self.counters["GLOBAL_POSITION_INT:implausible-jump"] in (1, 10, 100, 1000):
                self.say(f"position refused: a jump of {self.own.last_jump_m:.0f} m the boat cannot "
                         f"have sailed ({self.counters['GLOBAL_POSITION_INT:implausible-jump']} so far)", "warning")
        elif verdict == "confirmed":
            self.say(f"position jumped {self.own.last_jump_m:.0f} m and the fixes since agree: "
                     "following the new position", "warning")

    def _on_system_time(self, msg, wall_s: float) -> None:
        """UTC on the autopilot's clock (0: it has no GNSS time yet): a radar's sentence times."""
        if msg.time_unix_usec > 0 and msg.time_boot_ms > 0:
            self.traffic.set_utc(msg.time_unix_usec / 1e6, self.clock.local_s(msg.time_boot_ms))

    def _on_ais_vessel(self, msg, wall_s: float) -> None:
        position, static, tslc_s = inbound.ais_vessel(msg)
        self.traffic.report(position, static, self.clock.now_s(wall_s) - tslc_s, "AIS_VESSEL")

    def _on_mission(self, msg, wall_s: float) -> None:
        self.out.extend(self.missions.on_message(self.mav, msg, self.clock.now_s(wall_s)))

    def _on_mission_ack(self, msg, wall_s: float) -> None:
        self._on_mission(msg, wall_s)
        if msg.type == mavlink.MAV_MISSION_ACCEPTED and msg.target_system != self.mav.srcSystem:
            # the autopilot took an upload from a ground station: its plan may have changed
            self.missions.recheck("an upload from a ground station")

    def _on_param(self, msg, wall_s: float) -> None:
        if self.params.on_value(msg) == "WP_RADIUS" and self.guidance is not None:
            self.guidance.set_default_acceptance(self.params.values["WP_RADIUS"])
            log.info("WP_RADIUS %.1f m: waypoints without a radius of their own count as reached within it",
                     self.params.values["WP_RADIUS"])

    def _on_timesync(self, msg, wall_s: float) -> None:
        self.watch.delay.link.on_timesync(msg, wall_s)

    def _on_mission_current(self, msg, wall_s: float) -> None:
        self.progress.ap_seq = int(msg.seq)
        self.missions.on_total(int(msg.total))

    def _on_command_ack(self, msg, wall_s: float) -> None:
        log.info("command %d: result %d", msg.command, msg.result)

    def _on_statustext(self, msg, wall_s: float) -> None:
        log.info("autopilot says: %s", msg.text)

    _HANDLERS = {
        "GLOBAL_POSITION_INT": _on_position,
        "SYSTEM_TIME": _on_system_time,
        "AIS_VESSEL": _on_ais_vessel,
        "MISSION_COUNT": _on_mission,
        "MISSION_ITEM_INT": _on_mission,
        "MISSION_ACK": _on_mission_ack,
        "PARAM_VALUE": _on_param,
        "TIMESYNC": _on_timesync,
        "MISSION_CURRENT": _on_mission_current,
        "COMMAND_ACK": _on_command_ack,
        "STATUSTEXT": _on_statustext,
    }

    def _answer_ping(self, msg) -> None:
        """MAVLink's ping protocol: a request (target 0/0, or us) is answered to its sender with
        its own time and sequence; answers to others' pings are not ours."""
        ours = (msg.target_system, msg.target_component) in ((0, 0), (self.mav.srcSystem, 0),
                                                              (self.mav.srcSystem, self.mav.srcComponent))
        if not ours or (msg.get_srcSystem(), msg.get_srcComponent()) == (self.mav.srcSystem, self.mav.srcComponent):
            return
        self.counters["PING:answered"] += 1
        self.out.put(self.mav.ping_encode(msg.time_usec, msg.seq, msg.get_srcSystem(), msg.get_srcComponent()))

    def on_ais_line(self, line, wall_s: float) -> None:
        """One NMEA line from an AIS receiver (``!AIVDM``: same tracks as AIS_VESSEL, keyed by MMSI)
        or a radar (``$--TTM``/``$--TLL``: a track per radar target, ``fusion``)."""
        self.traffic.on_nmea(line, self.clock.now_s(wall_s))

    # --- output -----------------------------------------------------------------
    def say(self, text: str, severity: str = "info") -> None:
        """STATUSTEXT to the autopilot (and so to the ground station) plus a log line."""
        self.out.say(text, severity)

    def _say_all(self, texts) -> None:
        for text, severity in texts:
            self.say(text, severity)

    def tick(self, wall_s: float) -> list[tuple[int, object]]:
        out: list[tuple[int, object]] = []
        try:
            self._tick(wall_s, out)
        except Exception:
            self.counters["tick-error"] += 1
            log.exception("guidance step failed; holding")
        return out + self.out.take(self.links.active)

    def _tick(self, wall_s: float, out: list) -> None:
        self.out.now_s = self.clock.now_s(wall_s)       # the STATUSTEXT rate limit's clock
        if self.pace.heartbeat_due(wall_s):
            for link in range(len(self.links.last_beat_ap)):
                out.append((link, outbound.heartbeat(self.mav)))
        if self.autopilot is None:
            return
        ap_now = self.clock.now_s(wall_s)
        active, changed = self.links.choose(ap_now)
        if changed:
            which = "primary" if active == 0 else f"backup {active}"
            self.say(f"link: switched to {which}", "warning")
        self.out.extend(self.params.requests(self.mav, self.autopilot.system, self.autopilot.component, ap_now))
        ask = self.watch.delay.link.request(self.mav, wall_s)
        if ask is not None:
            self.out.put(ask)
        if self.missions.downloading:
            msgs, text = self.missions.poll(self.mav, self.autopilot.system, self.autopilot.component, ap_now)
            self.out.extend(msgs)
            if text:
                self.say(text)
            if self.missions.take_change():   # rebuilt from the nearest leg: the old item numbers mean nothing now
                self.guidance, self.progress.ap_seq = None, None
            if not self.missions.ready:
                return
        if self.guidance is None and not self._start_guidance(ap_now):
            return
        reminder = self.water.poll(ap_now)
        if reminder:
            self.say(reminder, "warning")
        if self.pace.control_due(ap_now, self.own.fresh):
            self.own.fresh = False
            self._control(ap_now)

    def _start_guidance(self, ap_now: float) -> bool:
        """The guidance for the mission, from the first fix on (False: not yet, or refused)."""
        fix = self.own.fix
        if fix is None:
            return False
        try:
            frame, self.guidance = build_guidance(self.config, self.mission, fix.lat_deg, fix.lon_deg,
                                                  self.progress.ap_seq, enc=self.chart)
        except MissionRefused as refused:
            more = len(refused.problems) - 1
            self.say(f"mission refused: {refused.problems[0]}" + (f" (and {more} more)" if more else ""),
                     "critical")
            for text in refused.problems[1:]:
                log.warning("mission refused: %s", text)
            self.missions.refuse(ap_now)
            return False
        self.traffic.set_frame(frame)
        self._say_all(self.water.on_mission(self.mission.world_known, self.authority.arm, ap_now))
        if not self.water.may_arm(self.authority.arm):
            self.authority.forbid_arming()
        self.guidance.set_default_acceptance(self.params.values.get("WP_RADIUS"))
        if self.view is not None:
            e0, n0 = frame.geodetic2enu(fix.lat_deg, fix.lon_deg)
            self.view.started(ap_now, frame, (e0, n0), self.guidance.waypoints_m, self.guidance.planner.grid)
        self.progress.started(self.guidance.index)
        if self.guidance.index > 0:
            self.say(f"picking the mission up at waypoint {self.guidance.index + 1} of "
                     f"{len(self.guidance.waypoints_m)}, not at the first")
        return True

    def _command(self, command: int, *params: float) -> None:
        ap = self.autopilot
        self.out.put(outbound.command_long(self.mav, ap.system, ap.component, command, *params))

    def _control(self, ap_now: float) -> None:
        ap = self.autopilot
        cfg = self.config
        guided = ap.custom_mode == MODE_GUIDED
        rtt = self.watch.delay.link.rtt_s(self.clock.rate)
        step = self.authority.observe(ap.armed, guided, MODE_NAMES.get(ap.custom_mode, str(ap.custom_mode)), ap_now,
                                      rtt)
        if step.say:
            self.say(step.say, step.severity)
        if step.ask_arm:
            self._command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        if step.ask_guided:
            self._command(mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, MODE_GUIDED)
        if step.state is State.FINISHED:
            if ap.armed and guided:   # held where she is until someone takes her
                self._send_setpoint(ap_now, self.own.heading_deg, 0.0)
            return
        if not step.steering:
            return
        fix = self.own.fix
        fix_age = ap_now - self.clock.local_s(fix.time_boot_ms) if fix else math.inf
        stop, texts = self.watch.failsafe.observe(fix_age, ap_now - max(self.links.last_beat_ap))
        self._say_all(texts)
        if stop:
            self._send_setpoint(ap_now, self.own.heading_deg, 0.0)
            return
        e, n = self.frame.geodetic2enu(fix.lat_deg, fix.lon_deg)
        # dead-reckon the fix to when this step's setpoint takes effect: its age on our clock,
        # plus the link's round trip (``latency``: our clock runs a one-way delay late, and the
        # setpoint takes another to arrive); the traffic is predicted to the same moment
        if self.progress.latency_changed(1.0 / cfg.rate_hz + rtt):
            # the planner checks each stopping path a control period plus the round trip long
            self.guidance.planner.set_command_latency(self.progress.latency_told_s)
        dt = max(0.0, ap_now - self.clock.local_s(fix.time_boot_ms)) + rtt
        if fix.cog_deg is not None:
            e += fix.speed_mps * dt * math.sin(math.radians(fix.cog_deg))
            n += fix.speed_mps * dt * math.cos(math.radians(fix.cog_deg))
        own = OwnShip(e, n, self.own.heading_deg, fix.speed_mps, ap_now)
        targets = self.traffic.targets(ap_now + rtt, (e, n))
        sp = self.guidance.step(Snapshot(own, targets))
        self.progress.last_mode = f"{sp.mode}: {sp.reason}"
        if self.view is not None:        # kept, and sent once the setpoint is on the wire (``DaemonView.flush``)
            self.view.step(ap_now, self.frame, own, (fix.lat_deg, fix.lon_deg), targets, sp, self.guidance.planner,
                           cfg.safe_distance_m, self.traffic.fusion.sources, lambda tid: self.traffic.ellipse(tid, ap_now))
        decision = decision_text(own, sp) if sp.mode == "local" else ""
        for ev in sp.events:
            self.say(encounter_text(ev, decision), "notice")
        log.debug("t=%.1f own (%.0f, %.0f) hdg %.0f %.1f m/s, %d targets -> %s %.0f deg %.2f m/s: %s",
                  ap_now, e, n, own.heading_deg, own.speed_mps, len(targets), sp.mode, sp.heading_deg,
                  sp.speed_mps, sp.reason)
        if self.guidance.finished:
            self.say(self.authority.finish().say)
            if cfg.arm:   # our own command: not a takeover
                self._command(mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, MODE_HOLD)
            self._send_setpoint(ap_now, self.own.heading_deg, 0.0)
            return
        self._say_all(self.watch.stopped.observe(ap_now, sp.speed_mps, sp.mode, sp.reason))
        self._say_all(self.watch.back_out.observe(sp.backing_out, sp.reason))
        seq = self.progress.item_to_tell(self.guidance.index, len(self.guidance.waypoints_m), self.mission.seqs)
        if seq is not None:
            self.out.put(self.mav.mission_set_current_encode(ap.system, ap.component, seq))
        factor, texts = self.watch.delay.factor(0.5 * rtt)
        self._say_all(texts)
        self._send_setpoint(ap_now, sp.heading_deg, sp.speed_mps * factor)

    def _send_setpoint(self, ap_now: float, heading_deg: float, speed_mps: float) -> None:
        ap = self.autopilot
        self.out.setpoint(self.clock.autopilot_ms(ap_now), ap.system, ap.component, heading_deg, speed_mps)
