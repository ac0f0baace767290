"""An ArduPilot-Rover-like autopilot (boat frame) as a pure state machine.

``handle(msg, link, t_s)`` takes one MAVLink message and returns the replies as
``(link, message)`` pairs (``link`` None = every link); ``step(t_s, dt_s)``
advances the vehicle; ``telemetry(t_s)`` returns the streams that are due. Time
is the simulated time; nothing here reads a clock or opens a socket.

Behaviour, as ArduPilot Rover 4.x shows it to a ground station or a companion:

* HEARTBEAT (MAV_TYPE_SURFACE_BOAT, MAV_AUTOPILOT_ARDUPILOTMEGA, custom modes
  MANUAL 0, HOLD 4, LOITER 5, AUTO 10, RTL 11, SMART_RTL 12, GUIDED 15), SYS_STATUS, GPS_RAW_INT,
  GLOBAL_POSITION_INT (5 Hz), ATTITUDE, VFR_HUD, HOME_POSITION, MISSION_CURRENT,
  MISSION_ITEM_REACHED; rates changeable by SET_MESSAGE_INTERVAL;
* the mission protocol server (upload, download, clear, set current) for the mission
  (type 0; item 0 is home, as ArduPilot keeps it), the geofence (type 1, ``sitl_bridge.fence``)
  and the rally points (type 2);
* the geofence with FENCE_ENABLE: a breach while armed is said ("Fence breach"), counted in
  FENCE_STATUS (1 Hz while enabled) and SYS_STATUS's geofence health, and acted on by
  FENCE_ACTION (0 report, 1 RTL, 2 HOLD);
* PING requests and TIMESYNC requests answered to their sender; REQUEST_DATA_STREAM;
* COMMAND_LONG (and COMMAND_INT) with COMMAND_ACK addressed to the sender: arm/disarm,
  DO_SET_MODE, DO_CHANGE_SPEED, MISSION_START, SET_MESSAGE_INTERVAL, REQUEST_MESSAGE,
  DO_FENCE_ENABLE (FENCE_ENABLE), DO_SET_HOME (here, or a given place: the mission's item 0),
  PREFLIGHT_REBOOT_SHUTDOWN (refused while armed; otherwise it comes back disarmed in HOLD,
  ``time_boot_ms`` and the packet sequence from 0), DO_PAUSE_CONTINUE (AUTO and GUIDED: stop
  where she is, in her mode, until continued or another mode is selected);
* GUIDED: SET_POSITION_TARGET_GLOBAL_INT / _LOCAL_NED with velocity + yaw
  (0x09E7) or velocity only, and SET_ATTITUDE_TARGET (yaw, thrust as a fraction
  of cruise speed); with no fresh setpoint for GUID_TIMEOUT (3 s) the boat stops
  and says why;
* AUTO sails the mission as ``usv_guidance.mission.Mission.legs`` reads it -- the one mission
  interpreter, as AP_Mission is Rover's: DO_CHANGE_SPEED where it stands (else WP_SPEED,
  else CRUISE_SPEED), each point reached within its acceptance radius (param2, else
  WP_RADIUS), holds (waypoint param1, LOITER_TIME, finite LOITER_TURNS), DO_JUMPs with
  Rover's repeat counts (-1 loops for ever), unsupported commands skipped; then holds
  ("Mission complete"). MISSION_CURRENT follows the item being sailed;
* the parameter protocol (``sitl_bridge.params``): PARAM_REQUEST_LIST, _READ and
  PARAM_SET over a Rover-like table the boat uses (speeds, radius, timeout, limits);
* GUIDED location targets: DO_REPOSITION, a guided MISSION_ITEM_INT (current = 2, as
  MAVProxy's ``guided LAT LON ALT`` sends it) and SET_POSITION_TARGET_GLOBAL_INT with a
  position (alone, or with a velocity whose magnitude is the speed): the boat sails there at
  the cruise speed and stops within WP_RADIUS ("Reached destination"); no timeout;
* RTL and SMART_RTL (also NAV_RETURN_TO_LAUNCH): straight home, then stop there; LOITER:
  hold the position where it was selected;
* HOLD, MANUAL and disarmed: the boat stops.
"""

from __future__ import annotations

import math

from usv_guidance.link.mav import (MODE_AUTO, MODE_GUIDED, MODE_HOLD, MODE_LOITER, MODE_MANUAL, MODE_NAMES,
                                     MODE_RTL, MODE_SMART_RTL, StatusTextJoiner, mavlink)
from usv_guidance.geo import LocalFrame
from usv_guidance.mission.model import Mission, MissionError, RoutePoint
from usv_guidance.geometry import bearing_deg, wrap_deg_360
from usv_guidance.kinematics import KinematicState, VesselLimits, step
from sitl_bridge.fence import Geofence
from sitl_bridge.mission_server import Item, MissionServer
from sitl_bridge.params import ParamTable, rover_table
from sitl_bridge.record import Thinned
from sitl_bridge.streams import DATA_STREAMS, DEFAULT_INTERVALS
from sitl_bridge import commands

FTP_ACK, FTP_NAK, FTP_ERR_UNKNOWN_COMMAND = 128, 129, 7   # MAVFTP opcodes and error code



class Autopilot(MissionServer):
    def __init__(self, frame: LocalFrame, start_m: tuple[float, float], heading_deg: float, cruise_speed_mps: float,
                 limits: VesselLimits, mav, *, route_m=(), system_id: int = 1, component_id: int = 1,
                 params: ParamTable | None = None, epoch_unix_s: float = 0.0) -> None:
        self.frame = frame
        self.mav = mav
        self.sysid, self.compid = system_id, component_id
        # the parameter table (sitl_bridge.params); the scenario's boat gives the defaults
        self.params = params or ParamTable(rover_table(cruise_speed_mps, limits.max_turn_rate_deg_s,
                                                       limits.max_accel_mps2, system_id))
        self._speed_override: float | None = None   # DO_CHANGE_SPEED, until the next
        self.state = KinematicState(start_m[0], start_m[1], heading_deg, 0.0)
        self.armed = False
        self.mode = MODE_HOLD
        self._asker = (0, 0)              # (system, component) of the command being answered
        self.boot_s = 0.0                 # the simulated time it last booted: time_boot_ms counts from it
        self.reboots = 0
        self.home_deg = frame.enu2geodetic(*start_m)
        # a mission as a ground station would have uploaded it: home, the speed, the route
        self.mission: list[Item] = [self._home_item()]
        if route_m:
            self.mission.append(Item(1, mavlink.MAV_FRAME_MISSION, mavlink.MAV_CMD_DO_CHANGE_SPEED, 0, 1,
                                     1.0, float(cruise_speed_mps), -1.0, 0.0, 0, 0, 0.0))
        for e, n in route_m:
            lat, lon = frame.enu2geodetic(e, n)
            self.mission.append(Item(len(self.mission), mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                     mavlink.MAV_CMD_NAV_WAYPOINT, 0, 1, 0.0, 0.0, 0.0, 0.0,
                                     int(round(lat * 1e7)), int(round(lon * 1e7)), 0.0))
        self.current_seq = 1 if len(self.mission) > 1 else 0
        self.fence_items: list[Item] = []         # mission type 1, as uploaded
        self.rally_items: list[Item] = []         # mission type 2, as uploaded
        self.geofence = Geofence()
        self.fence_breached = False
        self.fence_breach_count = 0
        self.fence_breach_time_ms = 0
        self._legs = None                         # AUTO's reading of the mission (Mission.legs), from current_seq
        self._leg: RoutePoint | None = None       # the point AUTO sails to
        self._hold_until_s: float | None = None   # AUTO holding at the point reached
        self.epoch_unix_s = epoch_unix_s   # SYSTEM_TIME's unix time at simulated 0 (0: no GPS time)
        self.intervals = dict(DEFAULT_INTERVALS)
        self.next_due = {name: 0.0 for name in self.intervals}
        self.guided_cmd: tuple[float, float, float] | None = None   # heading_deg, speed_mps, t_s
        self.goal_m: tuple[float, float] | None = None   # GUIDED location target, RTL's home, LOITER's spot
        self.goal_speed_mps: float | None = None          # a location target's own speed, if it gave one
        self._arrived_said = False
        self.guided_timed_out = False
        self._upload: dict | None = None
        self.statustexts: list[tuple[float, str]] = Thinned()   # what the autopilot said (bounded)
        self.received_texts: list[tuple[float, int, str]] = Thinned()   # what companions and GCS said
        self._texts = StatusTextJoiner()
        self.mode_log: list[tuple[float, str]] = []
        self.reached: list[tuple[float, int]] = []
        self.setpoint_times_s: list[float] = Thinned()   # when each guided setpoint arrived (bounded)
        self._setpoints = 0
        self.paused = False               # DO_PAUSE_CONTINUE 0, until 1 or a mode change
        self._pending: list = []
        self._t_s = 0.0

    @property
    def setpoints(self) -> int:
        """How many guided setpoints (velocity, attitude or location) have arrived."""
        return self._setpoints

    # --- parameters the boat uses ----------------------------------------------------
    @property
    def limits(self) -> VesselLimits:
        return VesselLimits(self.params["ATC_STR_RAT_MAX"], self.params["ATC_ACCEL_MAX"])

    @property
    def cruise_speed_mps(self) -> float:
        """AUTO speed: the last DO_CHANGE_SPEED, else WP_SPEED, else CRUISE_SPEED (as Rover)."""
        if self._speed_override is not None:
            return self._speed_override
        return self.params["WP_SPEED"] or self.params["CRUISE_SPEED"]

    @cruise_speed_mps.setter
    def cruise_speed_mps(self, value: float) -> None:
        self._speed_override = float(value)

    # --- helpers ----------------------------------------------------------------
    def _home_item(self) -> Item:
        lat, lon = self.home_deg
        return Item(0, mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_CMD_NAV_WAYPOINT, 0, 1, 0.0, 0.0, 0.0, 0.0,
                    int(round(lat * 1e7)), int(round(lon * 1e7)), 0.0)

    def say(self, text: str, severity=mavlink.MAV_SEVERITY_INFO) -> None:
        self.statustexts.append((self._t_s, text))
        self._pending.append((None, self.mav.statustext_encode(severity, text.encode("ascii", "replace")[:50])))

    def set_mode(self, mode: int) -> bool:
        if mode not in MODE_NAMES:
            return False
        if mode != self.mode:
            self.mode = mode
            self.mode_log.append((self._t_s, MODE_NAMES[mode]))
            self.goal_m = None
            self.paused = False
            self._arrived_said = False
            if mode == MODE_GUIDED:
                self.guided_cmd = None
                self.guided_timed_out = False
            elif mode in (MODE_RTL, MODE_SMART_RTL):   # home, then stop there (SMART_RTL: straight home too)
                self.goal_m = self.frame.geodetic2enu(*self.home_deg)
            elif mode == MODE_LOITER:                  # hold this position
                self.goal_m = (self.state.east_m, self.state.north_m)
            elif mode == MODE_AUTO:                    # resume at the current item
                self.set_current(self.current_seq)
        return True

    def set_current(self, seq: int) -> None:
        """The item AUTO sails next (``wp set``, a new mission, MISSION_START): read afresh from there."""
        self.current_seq = seq
        self._legs, self._leg, self._hold_until_s = None, None, None

    def _data_stream(self, msg, t_s: float) -> None:
        """REQUEST_DATA_STREAM: a group's rate in Hz (0 or stop: off; MAV_DATA_STREAM_ALL: every group)."""
        groups = DATA_STREAMS.values() if msg.req_stream_id == mavlink.MAV_DATA_STREAM_ALL else (
            [DATA_STREAMS[msg.req_stream_id]] if msg.req_stream_id in DATA_STREAMS else [])
        for group in groups:
            for name in group:
                on = msg.start_stop and msg.req_message_rate > 0
                self.intervals[name] = 1.0 / msg.req_message_rate if on else math.inf
                self.next_due[name] = t_s

    def _ftp_nak(self, msg) -> list:
        """MAVFTP is not served: every request gets a NAK "unknown command" at once, so a ground
        station that tries it first (MAVProxy fetches parameters over FTP) falls back to the
        parameter protocol without waiting for its timeouts."""
        p = bytes(msg.payload)
        if len(p) < 12 or p[3] in (FTP_ACK, FTP_NAK):
            return []
        seq = (int.from_bytes(p[0:2], "little") + 1) % 65536
        reply = (seq.to_bytes(2, "little") + bytes([p[2], FTP_NAK, 1, p[3], 0, 0]) + bytes(4)
                 + bytes([FTP_ERR_UNKNOWN_COMMAND]))
        return [self.mav.file_transfer_protocol_encode(0, msg.get_srcSystem(), msg.get_srcComponent(),
                                                       list(reply.ljust(251, b"\0")))]

    def _mission_current(self):
        """MISSION_CURRENT as Rover sends it: the total excludes home (item 0), with the state."""
        total = max(len(self.mission) - 1, 0)
        state = (mavlink.MISSION_STATE_NO_MISSION if total == 0 else
                 mavlink.MISSION_STATE_ACTIVE if self.mode == MODE_AUTO else mavlink.MISSION_STATE_NOT_STARTED)
        return self.mav.mission_current_encode(self.current_seq, total, state)

    def _ack(self, command: int, result: int):
        """COMMAND_ACK addressed to the command's sender, as ArduPilot's is (issue 31: 0/0 made
        a ground station that filters on its own ids drop it)."""
        system, component = self._asker
        return self.mav.command_ack_encode(command, result, 0, 0, system, component)

    # --- input ------------------------------------------------------------------
    def handle(self, msg, link: int, t_s: float) -> list:
        self._t_s = t_s
        kind = msg.get_type()
        out: list = []
        if kind == "BAD_DATA":
            return out
        target = getattr(msg, "target_system", None)
        if target not in (None, 0, self.sysid):
            return out
        # addressed to another component of this vehicle (a camera, the companion): not ours
        if getattr(msg, "target_component", 0) not in (0, self.compid):
            return out
        self._asker = (msg.get_srcSystem(), msg.get_srcComponent())
        if kind in ("COMMAND_LONG", "COMMAND_INT"):
            answer = self._command(msg, link, t_s)
            if answer is not None:        # (a reboot's ack went out before it, in _pending)
                out.append((link, answer))
        elif kind == "SET_MODE":   # acknowledged as Rover does: COMMAND_ACK for message id 11
            ok = self.set_mode(int(msg.custom_mode)) and bool(msg.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED)
            out.append((link, self._ack(mavlink.MAVLINK_MSG_ID_SET_MODE,
                                        mavlink.MAV_RESULT_ACCEPTED if ok else mavlink.MAV_RESULT_DENIED)))
        elif kind in ("SET_POSITION_TARGET_GLOBAL_INT", "SET_POSITION_TARGET_LOCAL_NED"):
            self._position_target(msg, t_s)
        elif kind == "SET_ATTITUDE_TARGET":
            self._attitude_target(msg, t_s)
        elif kind == "PING":
            # a request (addressed to nobody) is answered to its sender, as ArduPilot does; a
            # ping addressed to us is someone's answer to our ping (we send none)
            if msg.target_system == 0 and msg.target_component == 0:
                out.append((link, self.mav.ping_encode(msg.time_usec, msg.seq, msg.get_srcSystem(),
                                                       msg.get_srcComponent())))
        elif kind == "TIMESYNC":
            if msg.tc1 == 0:   # a request: answered with our time, as ArduPilot does
                out.append((link, self.mav.timesync_encode(int(t_s * 1e9), msg.ts1)))
        elif kind == "REQUEST_DATA_STREAM":
            self._data_stream(msg, t_s)
        elif kind == "FILE_TRANSFER_PROTOCOL":
            out.extend((link, m) for m in self._ftp_nak(msg))
        elif kind.startswith("PARAM_"):
            # a set is announced on every link, as ArduPilot does (a companion follows it too)
            to = None if kind == "PARAM_SET" else link
            out.extend((to, m) for m in self.params.handle(self.mav, msg))
        elif kind.startswith("MISSION_"):
            out.extend((link, m) for m in self._mission(msg, link, t_s))
        elif kind == "STATUSTEXT":
            text = self._texts.feed(msg)       # a long text comes in chunks: recorded whole
            if text is not None:
                self.received_texts.append((t_s, msg.get_srcComponent(), text))
            # route it on, as ArduPilot forwards a companion's words to the ground station
            out.append((None, msg))
        out.extend(self._pending)
        self._pending.clear()
        return out

    def _command(self, msg, link: int, t_s: float):
        """COMMAND_LONG / COMMAND_INT: ``commands.command``."""
        return commands.command(self, msg, link, t_s)

    def _autopilot_version(self):
        # what this SITL serves, and nothing more: no MAVFTP (refused)
        caps = (mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT
                | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
                | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT | mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
                | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
                | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
                | mavlink.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET
                | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST)   # integer parameters sent as float(value)
        return self.mav.autopilot_version_encode(caps, 0x04050000, 0, 0, 0, bytes(8), bytes(8), bytes(8), 0, 0, 1,
                                                 bytes(18))

    def _position_target(self, msg, t_s: float) -> None:
        if self.mode != MODE_GUIDED:
            return
        mask = msg.type_mask
        uses_velocity = not (mask & 0b11000)  # vx and vy not ignored
        uses_position = not (mask & 0b00011) and msg.get_type() == "SET_POSITION_TARGET_GLOBAL_INT"
        if uses_position:   # position only, or position + velocity (its magnitude the speed), as Rover takes them
            speed = math.hypot(float(msg.vx), float(msg.vy)) if uses_velocity else None
            self.go_to(msg.lat_int / 1e7, msg.lon_int / 1e7, speed if speed and math.isfinite(speed) else None)
            self._setpoints += 1
            self.setpoint_times_s.append(round(t_s, 3))
            return
        if not uses_velocity:
            return
        vn, ve = float(msg.vx), float(msg.vy)
        if not (math.isfinite(vn) and math.isfinite(ve)):
            return
        speed = math.hypot(vn, ve)
        if not mask & 0x400 and math.isfinite(msg.yaw):  # yaw used
            heading = wrap_deg_360(math.degrees(msg.yaw))
        elif speed > 1e-3:
            heading = float(bearing_deg(ve, vn))
        else:
            heading = self.state.heading_deg
        self._guided(heading, speed, t_s)

    def _attitude_target(self, msg, t_s: float) -> None:
        if self.mode != MODE_GUIDED:
            return
        w, x, y, z = msg.q
        yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        thrust = max(0.0, min(1.0, float(msg.thrust)))
        self._guided(wrap_deg_360(math.degrees(yaw)), thrust * self.cruise_speed_mps, t_s)

    def _guided(self, heading_deg: float, speed_mps: float, t_s: float) -> None:
        self.guided_cmd = (heading_deg, speed_mps, t_s)
        self.goal_m = None
        self._setpoints += 1
        self.setpoint_times_s.append(round(t_s, 3))
        if self.guided_timed_out:
            self.guided_timed_out = False
            self.say("guided: setpoints back")

    # --- the geofence ---------------------------------------------------------------------
    def _check_fence(self, t_s: float) -> None:
        """FENCE_ENABLE: a new breach while armed is counted, said, and acted on by FENCE_ACTION
        (0 report only, 1 RTL, 2 HOLD, 3 and 4 SmartRTL -- straight home here); the breach
        clears once the boat is back inside. As Rover, nothing is done in MANUAL or HOLD, or
        while RTL already takes her home."""
        if not self.params["FENCE_ENABLE"] or self.geofence.empty:
            self.fence_breached = False
            return
        now = self.geofence.breached(self.state.east_m, self.state.north_m)
        if now and not self.fence_breached and self.armed:
            self.fence_breach_count += 1
            self.fence_breach_time_ms = self._boot_ms(t_s)
            action = int(self.params["FENCE_ACTION"])
            self.say("Fence breach", mavlink.MAV_SEVERITY_CRITICAL)
            if action and self.mode not in (MODE_MANUAL, MODE_HOLD, MODE_RTL, MODE_SMART_RTL):
                self.set_mode(MODE_HOLD if action == 2 else MODE_RTL)
        self.fence_breached = now

    # --- the vehicle ---------------------------------------------------------------
    def step(self, t_s: float, dt_s: float) -> list:
        self._t_s = t_s
        heading, speed = self.state.heading_deg, 0.0
        if self.armed and self.goal_m is not None and self.mode in (MODE_GUIDED, MODE_RTL, MODE_SMART_RTL, MODE_LOITER):
            heading, speed, arrived = self._drive_to(*self.goal_m, self.params["WP_RADIUS"], self.goal_speed_mps)
            if arrived and not self._arrived_said and self.mode != MODE_LOITER:
                self._arrived_said = True
                self.say("Reached destination")
        elif self.armed and self.mode == MODE_GUIDED:
            cmd = self.guided_cmd
            timeout = self.params["GUID_TIMEOUT"]
            if cmd is not None and t_s - cmd[2] <= timeout:
                heading, speed = cmd[0], cmd[1]
            elif cmd is not None and not self.guided_timed_out:
                self.guided_timed_out = True
                self.say(f"guided: no setpoint for {timeout:g} s: stopping", mavlink.MAV_SEVERITY_WARNING)
        elif self.armed and self.mode == MODE_AUTO:
            heading, speed = self._auto()
        if self.paused:                      # DO_PAUSE_CONTINUE: stopped where she is, in her mode
            speed = 0.0
        self.state = step(self.state, heading, speed, dt_s, self.limits)
        self._check_fence(t_s)
        out = list(self._pending)
        self._pending.clear()
        return out

    def _drive_to(self, east_m: float, north_m: float, radius_m: float, speed_mps: float | None = None):
        """(heading, speed, arrived) toward a point: cruise speed, slowing to stop within the radius."""
        s = self.state
        d = math.hypot(east_m - s.east_m, north_m - s.north_m)
        if d <= radius_m:
            return s.heading_deg, 0.0, True
        speed = min(speed_mps or self.cruise_speed_mps, math.sqrt(2 * self.limits.max_accel_mps2 * (d - 0.5 * radius_m)))
        return float(bearing_deg(east_m - s.east_m, north_m - s.north_m)), speed, False

    def go_to(self, lat_deg: float, lon_deg: float, speed_mps: float | None = None) -> bool:
        """A GUIDED location target (DO_REPOSITION, a guided MISSION_ITEM, a position SET_POSITION_TARGET)."""
        if self.mode != MODE_GUIDED or not (math.isfinite(lat_deg) and math.isfinite(lon_deg)):
            return False
        self.goal_m = self.frame.geodetic2enu(lat_deg, lon_deg)
        self.goal_speed_mps = speed_mps if speed_mps and speed_mps > 0 else None
        self.guided_cmd = None
        self._arrived_said = False
        return True

    def mission_model(self) -> Mission:
        """The stored items as the mission interpreter reads them (item 0 is home)."""
        return Mission.from_mavlink_items([(it.command, it.frame, it.param1, it.param2, it.param3, it.param4,
                                            it.x / 1e7, it.y / 1e7, it.z) for it in self.mission], "SITL mission")

    def _auto(self) -> tuple[float, float]:
        stop = (self.state.heading_deg, 0.0)
        if not 0 < self.current_seq < len(self.mission):
            return stop
        if self._legs is None:
            self._legs = self.mission_model().legs(self.cruise_speed_mps, max_repeats=None, start_seq=self.current_seq)
        while True:
            if self._leg is None:
                try:
                    self._leg = next(self._legs)
                except StopIteration:
                    self.current_seq = len(self.mission)
                    self.say("Mission complete")
                    return stop
                except MissionError as err:
                    self.current_seq = len(self.mission)
                    self.say(f"Mission: {err.message}"[:50], mavlink.MAV_SEVERITY_WARNING)
                    return stop
                self.current_seq = self._leg.seq
                if self._leg.speed_changed:
                    self.cruise_speed_mps = self._leg.speed_mps
            leg = self._leg
            e, n = self.frame.geodetic2enu(leg.lat_deg, leg.lon_deg)
            if self._hold_until_s is None:
                heading, speed, arrived = self._drive_to(e, n, leg.acceptance_m or self.params["WP_RADIUS"])
                if not arrived:
                    return heading, speed
                self.reached.append((self._t_s, leg.seq))
                self._pending.append((None, self.mav.mission_item_reached_encode(leg.seq)))
                if not leg.hold_s:
                    self._leg = None
                    continue
                self._hold_until_s = self._t_s + leg.hold_s
            if self._t_s < self._hold_until_s:
                return stop
            self._leg, self._hold_until_s = None, None

    # --- telemetry --------------------------------------------------------------------
    def telemetry(self, t_s: float) -> list:
        out = []
        for name, interval in self.intervals.items():
            if name == "FENCE_STATUS" and not self.params["FENCE_ENABLE"]:
                continue
            if math.isfinite(interval) and t_s >= self.next_due[name]:
                self.next_due[name] = t_s + interval
                out.append((None, self._stream(name, t_s)))
        return out

    def _boot_ms(self, t_s: float) -> int:
        """``time_boot_ms`` at simulated time ``t_s``: since the last (re)boot."""
        return int((t_s - self.boot_s) * 1000) & 0xFFFFFFFF

    def reboot(self, t_s: float) -> None:
        """As Rover comes back from MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN: disarmed, in HOLD, its clock
        (time_boot_ms) and its packet sequence from 0, mission and parameters kept (they are in
        its storage); the hull keeps the way she has, with no thrust."""
        self.boot_s = t_s
        self.armed = False
        self.mode = MODE_HOLD
        self.mav.seq = 0
        self.reboots += 1
        for name in self.next_due:
            self.next_due[name] = t_s

    def _stream(self, name: str, t_s: float):
        mav, s = self.mav, self.state
        ms = self._boot_ms(t_s)
        lat, lon = self.frame.enu2geodetic(s.east_m, s.north_m)
        lat7, lon7 = int(round(lat * 1e7)), int(round(lon * 1e7))
        rad = math.radians(s.heading_deg)
        vn, ve = s.speed_mps * math.cos(rad), s.speed_mps * math.sin(rad)
        if name == "HEARTBEAT":
            base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (mavlink.MAV_MODE_FLAG_SAFETY_ARMED if self.armed else 0)
            if self.mode == MODE_GUIDED:
                base |= mavlink.MAV_MODE_FLAG_GUIDED_ENABLED
            if self.mode == MODE_AUTO:
                base |= mavlink.MAV_MODE_FLAG_AUTO_ENABLED
            return mav.heartbeat_encode(mavlink.MAV_TYPE_SURFACE_BOAT, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, base,
                                        self.mode, mavlink.MAV_STATE_ACTIVE if self.armed else mavlink.MAV_STATE_STANDBY)
        if name == "GLOBAL_POSITION_INT":
            return mav.global_position_int_encode(ms, lat7, lon7, 0, 0, int(round(vn * 100)), int(round(ve * 100)), 0,
                                                  int(round(s.heading_deg * 100)) % 36000)
        if name == "ATTITUDE":
            yaw = math.atan2(math.sin(rad), math.cos(rad))
            return mav.attitude_encode(ms, 0.0, 0.0, yaw, 0.0, 0.0, 0.0)
        if name == "VFR_HUD":
            throttle = int(round(100 * s.speed_mps / max(self.cruise_speed_mps, 0.1)))
            return mav.vfr_hud_encode(s.speed_mps, s.speed_mps, int(round(s.heading_deg)) % 360, min(100, throttle), 0.0, 0.0)
        if name == "GPS_RAW_INT":
            return mav.gps_raw_int_encode(int(t_s * 1e6), mavlink.GPS_FIX_TYPE_3D_FIX, lat7, lon7, 0, 80, 120,
                                          int(round(s.speed_mps * 100)), int(round(s.heading_deg * 100)) % 36000, 14)
        if name == "SYS_STATUS":
            sensors = mavlink.MAV_SYS_STATUS_SENSOR_GPS | mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG
            # the geofence as ArduPilot reports it: present and enabled with FENCE_ENABLE, and
            # healthy while not breached; a missing health bit is what MAVProxy announces as
            # "fence breach"
            fence = mavlink.MAV_SYS_STATUS_GEOFENCE if self.params["FENCE_ENABLE"] else 0
            healthy = 0 if fence and self.fence_breached else mavlink.MAV_SYS_STATUS_GEOFENCE
            return mav.sys_status_encode(sensors | fence, sensors | fence, sensors | healthy,
                                         100, 12600, -1, 90, 0, 0, 0, 0, 0, 0)
        if name == "FENCE_STATUS":
            return mav.fence_status_encode(int(self.fence_breached), self.fence_breach_count,
                                           mavlink.FENCE_BREACH_BOUNDARY if self.fence_breach_count else
                                           mavlink.FENCE_BREACH_NONE, self.fence_breach_time_ms,
                                           mavlink.FENCE_MITIGATE_UNKNOWN)
        if name == "HOME_POSITION":
            hl, hn = self.home_deg
            return mav.home_position_encode(int(round(hl * 1e7)), int(round(hn * 1e7)), 0, 0.0, 0.0, 0.0,
                                            [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, int(t_s * 1e6))
        if name == "MISSION_CURRENT":
            return self._mission_current()
        if name == "NAV_CONTROLLER_OUTPUT":
            nav, target, dist = self._nav_target()
            return mav.nav_controller_output_encode(0.0, 0.0, int(round(nav)) % 360, int(round(target)) % 360,
                                                    min(int(round(dist)), 65535), 0.0, 0.0, 0.0)
        if name == "BATTERY_STATUS":
            cells = [12600] + [65535] * 9
            return mav.battery_status_encode(0, mavlink.MAV_BATTERY_FUNCTION_ALL, mavlink.MAV_BATTERY_TYPE_LIPO,
                                             32767, cells, -1, -1, -1, 90)
        if name == "SYSTEM_TIME":
            unix_us = int((self.epoch_unix_s + t_s) * 1e6) if self.epoch_unix_s else 0
            return mav.system_time_encode(unix_us, ms)
        if name == "EKF_STATUS_REPORT":
            flags = (mavlink.EKF_ATTITUDE | mavlink.EKF_VELOCITY_HORIZ | mavlink.EKF_POS_HORIZ_REL
                     | mavlink.EKF_POS_HORIZ_ABS | mavlink.EKF_PRED_POS_HORIZ_REL | mavlink.EKF_PRED_POS_HORIZ_ABS)
            return mav.ekf_status_report_encode(flags, 0.05, 0.05, 0.05, 0.05, 0.0)
        if name == "POSITION_TARGET_GLOBAL_INT":
            heading, speed = (self.guided_cmd[0], self.guided_cmd[1]) if self.guided_cmd else (s.heading_deg, 0.0)
            hr = math.radians(heading)
            return mav.position_target_global_int_encode(ms, mavlink.MAV_FRAME_GLOBAL_INT, 0x09E7, lat7, lon7, 0.0,
                                                         speed * math.cos(hr), speed * math.sin(hr), 0.0, 0.0, 0.0,
                                                         0.0, math.atan2(math.sin(hr), math.cos(hr)), 0.0)
        raise KeyError(name)

    def _nav_target(self) -> tuple[float, float, float]:
        """(course steered, bearing to the target, distance to it) for NAV_CONTROLLER_OUTPUT."""
        s = self.state
        if self.mode == MODE_AUTO and self._leg is not None:
            e, n = self.frame.geodetic2enu(self._leg.lat_deg, self._leg.lon_deg)
            b = float(bearing_deg(e - s.east_m, n - s.north_m))
            return b, b, math.hypot(e - s.east_m, n - s.north_m)
        if self.mode == MODE_GUIDED and self.guided_cmd is not None:
            return self.guided_cmd[0], self.guided_cmd[0], 0.0
        return s.heading_deg, s.heading_deg, 0.0
