"""The SITL's answers to COMMAND_LONG and COMMAND_INT, as ArduPilot Rover gives them: each
with a COMMAND_ACK addressed to its sender (``Autopilot._ack``), executed only when Rover would
(a reboot never while armed, a mode only if Rover has it)."""

from __future__ import annotations

import math

from usv_guidance.link.mav import MODE_AUTO, MODE_GUIDED, MODE_RTL, mavlink
from sitl_bridge.streams import DEFAULT_INTERVALS, STREAM_IDS


def command(ap, msg, link: int, t_s: float):
    """``msg`` (a command for ``ap``, an ``autopilot.Autopilot``): its COMMAND_ACK, or None when
    the ack is already on its way (a reboot's goes out before the autopilot goes down)."""
    c = msg.command
    p1, p2 = msg.param1, msg.param2
    A = mavlink
    if c == A.MAV_CMD_COMPONENT_ARM_DISARM:
        want = p1 >= 0.5
        if want != ap.armed:
            ap.armed = want
            ap.say("Armed" if want else "Disarmed")
        return ap._ack(c, A.MAV_RESULT_ACCEPTED)
    if c == A.MAV_CMD_DO_SET_MODE:
        ok = ap.set_mode(int(p2)) if int(p1) & A.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED else False
        return ap._ack(c, A.MAV_RESULT_ACCEPTED if ok else A.MAV_RESULT_DENIED)
    if c == A.MAV_CMD_DO_CHANGE_SPEED:
        if p2 > 0:
            ap.cruise_speed_mps = float(p2)
            return ap._ack(c, A.MAV_RESULT_ACCEPTED)
        return ap._ack(c, A.MAV_RESULT_DENIED)
    if c == A.MAV_CMD_MISSION_START:
        if not ap.armed or len(ap.mission) < 2:
            return ap._ack(c, A.MAV_RESULT_DENIED)
        ap.set_current(1)
        ap.set_mode(MODE_AUTO)
        return ap._ack(c, A.MAV_RESULT_ACCEPTED)
    if c == A.MAV_CMD_SET_MESSAGE_INTERVAL:
        name = STREAM_IDS.get(int(p1))
        if name is None:
            return ap._ack(c, A.MAV_RESULT_DENIED)
        if p2 < 0:
            ap.intervals[name] = math.inf
        elif p2 == 0:
            ap.intervals[name] = DEFAULT_INTERVALS[name]
        else:
            ap.intervals[name] = p2 / 1e6
        ap.next_due[name] = t_s
        return ap._ack(c, A.MAV_RESULT_ACCEPTED)
    if c == A.MAV_CMD_REQUEST_MESSAGE:
        msg_id = int(p1)
        if msg_id == A.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            ap._pending.append((link, ap._autopilot_version()))
        elif msg_id in STREAM_IDS:
            ap._pending.append((link, ap._stream(STREAM_IDS[msg_id], t_s)))
        else:
            return ap._ack(c, A.MAV_RESULT_UNSUPPORTED)
        return ap._ack(c, A.MAV_RESULT_ACCEPTED)
    if c == A.MAV_CMD_DO_REPOSITION:
        if msg.get_type() == "COMMAND_INT":
            lat, lon = msg.x / 1e7, msg.y / 1e7
        else:
            lat, lon = msg.param5, msg.param6
        if ap.mode != MODE_GUIDED and int(p2) & A.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE:
            ap.set_mode(MODE_GUIDED)
        ok = ap.go_to(lat, lon, p1 if p1 > 0 else None)
        return ap._ack(c, A.MAV_RESULT_ACCEPTED if ok else A.MAV_RESULT_DENIED)
    if c == A.MAV_CMD_NAV_RETURN_TO_LAUNCH:
        return ap._ack(c, A.MAV_RESULT_ACCEPTED if ap.set_mode(MODE_RTL) else A.MAV_RESULT_DENIED)
    if c == A.MAV_CMD_GET_HOME_POSITION:
        ap._pending.append((link, ap._stream("HOME_POSITION", t_s)))
        return ap._ack(c, A.MAV_RESULT_ACCEPTED)
    if c == A.MAV_CMD_DO_SET_MISSION_CURRENT:
        seq = int(p1)
        if not 0 < seq < len(ap.mission):
            return ap._ack(c, A.MAV_RESULT_DENIED)
        ap.set_current(seq)
        ap._pending.append((None, ap._mission_current()))
        return ap._ack(c, A.MAV_RESULT_ACCEPTED)
    if c == A.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
        ap._pending.append((link, ap._autopilot_version()))
        return ap._ack(c, A.MAV_RESULT_ACCEPTED)
    if c == A.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN:     # MAVProxy's "reboot": as Rover, never while armed
        if int(p1) not in (1, 3):
            return ap._ack(c, A.MAV_RESULT_UNSUPPORTED)
        if ap.armed:
            return ap._ack(c, A.MAV_RESULT_FAILED)
        ack = ap._ack(c, A.MAV_RESULT_ACCEPTED)      # sent before it goes down, as Rover's
        ap._pending.append((None, ack))
        ap.reboot(t_s)
        return None
    if c == A.MAV_CMD_DO_PAUSE_CONTINUE:        # 0 pause, 1 continue: AUTO and GUIDED only, as Rover
        if ap.mode not in (MODE_AUTO, MODE_GUIDED) or int(p1) not in (0, 1):
            return ap._ack(c, A.MAV_RESULT_FAILED if int(p1) in (0, 1) else A.MAV_RESULT_DENIED)
        ap.paused = int(p1) == 0
        return ap._ack(c, A.MAV_RESULT_ACCEPTED)
    if c == A.MAV_CMD_DO_FENCE_ENABLE:      # MAVProxy's "fence enable|disable": FENCE_ENABLE, as Rover
        if int(p1) not in (0, 1):
            return ap._ack(c, A.MAV_RESULT_DENIED)
        ap.params.set("FENCE_ENABLE", float(int(p1)))
        return ap._ack(c, A.MAV_RESULT_ACCEPTED)
    if c == A.MAV_CMD_DO_SET_HOME:          # param1 1: here; else param5/6 (x/y of COMMAND_INT)
        if p1 >= 0.5:
            lat, lon = ap.frame.enu2geodetic(ap.state.east_m, ap.state.north_m)
        elif msg.get_type() == "COMMAND_INT":
            lat, lon = msg.x / 1e7, msg.y / 1e7
        else:
            lat, lon = msg.param5, msg.param6
        if not (math.isfinite(lat) and math.isfinite(lon) and -90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0) \
                or (lat == 0.0 and lon == 0.0):
            return ap._ack(c, A.MAV_RESULT_DENIED)
        ap.home_deg = (float(lat), float(lon))
        ap.mission[0] = ap._home_item()
        ap._pending.append((None, ap._stream("HOME_POSITION", t_s)))
        return ap._ack(c, A.MAV_RESULT_ACCEPTED)
    return ap._ack(c, A.MAV_RESULT_UNSUPPORTED)
