"""The SITL autopilot's MAVLink behaviour, message by message (no sockets)."""

import math

import pytest
from mavhelpers import FRAME, GCS, wire

from sitl_bridge.autopilot import Autopilot
from usv_guidance.link.mav import MODE_AUTO, MODE_GUIDED, MODE_HOLD, MODE_LOITER, MODE_RTL, encoder, mavlink
from usv_guidance.kinematics import VesselLimits

A = mavlink


@pytest.fixture
def ap():
    return Autopilot(FRAME, (0.0, 0.0), 0.0, 2.0, VesselLimits(90.0, 1.0), encoder(1, 1),
                     route_m=[(0.0, 20.0), (20.0, 20.0)])


def send(ap, msg, t=0.0):
    return [m for _, m in ap.handle(wire(msg, GCS), 0, t)]


def command(ap, cmd, *params, t=0.0):
    p = list(params) + [0.0] * (7 - len(params))
    out = send(ap, GCS.command_long_encode(1, 1, cmd, 0, *p), t)
    acks = [m for m in out if m.get_type() == "COMMAND_ACK"]
    assert len(acks) == 1 and acks[0].command == cmd
    return acks[0].result, out


def run(ap, seconds, t0=0.0, dt=0.1):
    out, t = [], t0
    for _ in range(int(round(seconds / dt))):
        out.extend(m for _, m in ap.step(t, dt))
        t += dt
    return out, t


def test_heartbeat_is_an_ardupilot_boat(ap):
    hb = ap._stream("HEARTBEAT", 0.0)
    assert (hb.type, hb.autopilot, hb.custom_mode) == (A.MAV_TYPE_SURFACE_BOAT, A.MAV_AUTOPILOT_ARDUPILOTMEGA, MODE_HOLD)
    assert not hb.base_mode & A.MAV_MODE_FLAG_SAFETY_ARMED
    assert command(ap, A.MAV_CMD_COMPONENT_ARM_DISARM, 1)[0] == A.MAV_RESULT_ACCEPTED
    assert ap._stream("HEARTBEAT", 0.0).base_mode & A.MAV_MODE_FLAG_SAFETY_ARMED


def test_modes_and_unknown_commands(ap):
    assert command(ap, A.MAV_CMD_DO_SET_MODE, A.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, MODE_GUIDED)[0] == A.MAV_RESULT_ACCEPTED
    assert ap.mode == MODE_GUIDED
    assert command(ap, A.MAV_CMD_DO_SET_MODE, A.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 99)[0] == A.MAV_RESULT_DENIED
    assert command(ap, A.MAV_CMD_NAV_TAKEOFF)[0] == A.MAV_RESULT_UNSUPPORTED
    assert command(ap, A.MAV_CMD_DO_CHANGE_SPEED, 1, 4.5)[0] == A.MAV_RESULT_ACCEPTED
    assert ap.cruise_speed_mps == 4.5


def test_telemetry_streams_and_message_interval(ap):
    names = {m.get_type() for _, m in ap.telemetry(0.0)}
    assert names >= {"HEARTBEAT", "SYS_STATUS", "GPS_RAW_INT", "GLOBAL_POSITION_INT", "ATTITUDE", "VFR_HUD",
                     "HOME_POSITION", "MISSION_CURRENT"}
    gpi = [m for t in [0.2 * k for k in range(1, 11)] for _, m in ap.telemetry(t)
           if m.get_type() == "GLOBAL_POSITION_INT"]
    assert len(gpi) == 10  # 5 Hz
    assert command(ap, A.MAV_CMD_SET_MESSAGE_INTERVAL, A.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, -1)[0] == A.MAV_RESULT_ACCEPTED
    assert not [m for _, m in ap.telemetry(5.0) if m.get_type() == "GLOBAL_POSITION_INT"]
    result, out = command(ap, A.MAV_CMD_REQUEST_MESSAGE, A.MAVLINK_MSG_ID_HOME_POSITION)
    assert result == A.MAV_RESULT_ACCEPTED and [m for m in out if m.get_type() == "HOME_POSITION"]


def test_mission_upload_then_download_is_identical(ap):
    lat, lon = FRAME.enu2geodetic(50.0, 80.0)
    items = [GCS.mission_item_int_encode(1, 1, s, A.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, A.MAV_CMD_NAV_WAYPOINT, 0, 1,
                                         0.0, 3.0 + s, 0.0, float("nan"), int(lat * 1e7) + s, int(lon * 1e7), 0.0)
             for s in range(3)]
    out = send(ap, GCS.mission_count_encode(1, 1, 3, 0))
    for k in range(3):
        assert [m.seq for m in out if m.get_type() == "MISSION_REQUEST_INT"] == [k]
        out = send(ap, items[k])
    assert [m.type for m in out if m.get_type() == "MISSION_ACK"] == [A.MAV_MISSION_ACCEPTED]
    out = send(ap, GCS.mission_request_list_encode(1, 1, 0))
    assert out[0].get_type() == "MISSION_COUNT" and out[0].count == 3
    for k in range(3):
        got = send(ap, GCS.mission_request_int_encode(1, 1, k, 0))[0]
        assert (got.seq, got.command, got.x, got.y, got.param2) == (k, A.MAV_CMD_NAV_WAYPOINT, items[k].x, items[k].y,
                                                                    items[k].param2)
    out = send(ap, GCS.mission_clear_all_encode(1, 1, 0))
    assert out[0].type == A.MAV_MISSION_ACCEPTED and len(ap.mission) == 1


def guided(ap):
    command(ap, A.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    command(ap, A.MAV_CMD_DO_SET_MODE, A.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, MODE_GUIDED)


@pytest.mark.parametrize("kind, expected_heading, expected_speed", [
    ("velocity+yaw", 90.0, 1.5),    # yaw wins over the velocity's direction
    ("velocity-only", 45.0, 1.5),
    ("attitude", 270.0, 1.0),       # thrust 0.5 of cruise 2.0
], ids=str)
def test_guided_setpoints_as_rover_takes_them(ap, kind, expected_heading, expected_speed):
    guided(ap)
    t = 0.0
    for _ in range(40):
        if kind == "velocity+yaw":
            v = 1.5 / math.sqrt(2)
            msg = GCS.set_position_target_global_int_encode(0, 1, 1, A.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 0x09E7, 0, 0,
                                                            0, v, v, 0, 0, 0, 0, math.radians(90.0), 0)
        elif kind == "velocity-only":
            v = 1.5 / math.sqrt(2)
            msg = GCS.set_position_target_local_ned_encode(0, 1, 1, A.MAV_FRAME_LOCAL_NED, 0x0DE7, 0, 0, 0, v, v, 0,
                                                           0, 0, 0, 0, 0)
        else:
            yaw = math.radians(270.0)
            q = [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
            msg = GCS.set_attitude_target_encode(0, 1, 1, 0b00000111, q, 0, 0, 0, 0.5)
        send(ap, msg, t)
        _, t = run(ap, 0.5, t)
    assert ap.state.heading_deg == pytest.approx(expected_heading, abs=0.5)
    assert ap.state.speed_mps == pytest.approx(expected_speed, abs=0.01)


def test_guided_timeout_stops_the_boat_and_says_why(ap):
    guided(ap)
    send(ap, GCS.set_position_target_global_int_encode(0, 1, 1, 6, 0x09E7, 0, 0, 0, 2.0, 0, 0, 0, 0, 0, 0.0, 0), 0.0)
    out, t = run(ap, 2.5)
    assert ap.state.speed_mps == pytest.approx(2.0)
    out, t = run(ap, 3.0, t)
    texts = [m.text for m in out if m.get_type() == "STATUSTEXT"]
    assert any("no setpoint for 3 s" in x for x in texts)
    assert ap.state.speed_mps == pytest.approx(0.0)


def test_auto_sails_the_mission_and_reports_each_waypoint(ap):
    command(ap, A.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert command(ap, A.MAV_CMD_MISSION_START)[0] == A.MAV_RESULT_ACCEPTED
    assert ap.mode == MODE_AUTO
    out, t = run(ap, 60.0)
    reached = [m.seq for m in out if m.get_type() == "MISSION_ITEM_REACHED"]
    assert reached == [2, 3]   # item 1 is the DO_CHANGE_SPEED
    assert math.hypot(ap.state.east_m - 20.0, ap.state.north_m - 20.0) <= 2.0
    assert ap.state.speed_mps == pytest.approx(0.0, abs=0.6)


def test_statustext_from_a_companion_is_routed_on(ap):
    comp = encoder(1, A.MAV_COMP_ID_ONBOARD_COMPUTER)
    out = ap.handle(wire(comp.statustext_encode(6, b"head-on with 257000001: alter to starboard"), comp), 0, 1.0)
    assert [(link, m.get_type()) for link, m in out] == [(None, "STATUSTEXT")]
    assert ap.received_texts[-1][2] == "head-on with 257000001: alter to starboard"


def test_set_mode_is_acknowledged_and_commands_for_other_components_are_not_executed(ap):
    out = send(ap, GCS.set_mode_encode(1, A.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, MODE_GUIDED))
    acks = [m for m in out if m.get_type() == "COMMAND_ACK"]
    assert ap.mode == MODE_GUIDED and [(a.command, a.result) for a in acks] == [(A.MAVLINK_MSG_ID_SET_MODE,
                                                                                  A.MAV_RESULT_ACCEPTED)]
    out = send(ap, GCS.set_mode_encode(1, A.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 99))
    assert [m.result for m in out if m.get_type() == "COMMAND_ACK"] == [A.MAV_RESULT_DENIED]
    # an arm command for the camera (component 100) is neither executed nor answered by the autopilot
    out = send(ap, GCS.command_long_encode(1, A.MAV_COMP_ID_CAMERA, A.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0))
    assert not ap.armed and not [m for m in out if m.get_type() == "COMMAND_ACK"]
    assert command(ap, A.MAV_CMD_COMPONENT_ARM_DISARM, 1)[0] == A.MAV_RESULT_ACCEPTED and ap.armed


def test_mission_current_reports_the_total_without_home(ap):
    mc = ap._stream("MISSION_CURRENT", 0.0)
    # home, DO_CHANGE_SPEED and 2 waypoints: items 1..3
    assert (mc.seq, mc.total, mc.mission_state) == (1, 3, A.MISSION_STATE_NOT_STARTED)


def test_sys_status_reports_no_fence_breach(ap):
    """MAVProxy says "fence breach" when the geofence health bit is missing: it never is, as
    this SITL keeps no fence; FENCE_ENABLE makes the fence present and enabled."""
    st = ap._stream("SYS_STATUS", 0.0)
    assert st.onboard_control_sensors_health & A.MAV_SYS_STATUS_GEOFENCE
    assert not st.onboard_control_sensors_enabled & A.MAV_SYS_STATUS_GEOFENCE
    ap.params.set("FENCE_ENABLE", 1)
    st = ap._stream("SYS_STATUS", 0.0)
    assert st.onboard_control_sensors_enabled & st.onboard_control_sensors_health & A.MAV_SYS_STATUS_GEOFENCE


def test_mavftp_is_refused_at_once_so_a_ground_station_falls_back(ap):
    # MAVProxy's first parameter fetch: OpenFileRO (opcode 4) of @PARAM/param.pck, sequence 7
    req = (7).to_bytes(2, "little") + bytes([3, 4, 16, 0, 0, 0]) + bytes(4) + b"@PARAM/param.pck"
    out = send(ap, GCS.file_transfer_protocol_encode(0, 1, 1, list(req.ljust(251, b"\0"))))
    (nak,) = [m for m in out if m.get_type() == "FILE_TRANSFER_PROTOCOL"]
    p = bytes(nak.payload)
    assert int.from_bytes(p[0:2], "little") == 8 and p[2] == 3            # next sequence, same session
    assert (p[3], p[4], p[5], p[12]) == (129, 1, 4, 7)                     # NAK of OpenFileRO: unknown command
    assert (nak.target_system, nak.target_component) == (255, 190)


def test_rover_default_streams_and_the_requests_ground_stations_make(ap):
    kinds = {m.get_type() for k in range(20) for _, m in ap.telemetry(0.1 * k)}
    assert {"NAV_CONTROLLER_OUTPUT", "BATTERY_STATUS", "SYSTEM_TIME", "EKF_STATUS_REPORT",
            "POSITION_TARGET_GLOBAL_INT"} <= kinds
    # TIMESYNC: a request (tc1 = 0) is answered with our time and its ts1
    (ts,) = [m for m in send(ap, GCS.timesync_encode(0, 123456), 5.0) if m.get_type() == "TIMESYNC"]
    assert ts.ts1 == 123456 and ts.tc1 == 5_000_000_000
    assert not [m for m in send(ap, GCS.timesync_encode(7, 1), 5.0) if m.get_type() == "TIMESYNC"]
    # REQUEST_DATA_STREAM: POSITION at 1 Hz, then EXTRA3 off
    send(ap, GCS.request_data_stream_encode(1, 1, A.MAV_DATA_STREAM_POSITION, 1, 1))
    assert ap.intervals["GLOBAL_POSITION_INT"] == 1.0
    send(ap, GCS.request_data_stream_encode(1, 1, A.MAV_DATA_STREAM_EXTRA3, 0, 0))
    assert math.isinf(ap.intervals["SYSTEM_TIME"]) and math.isinf(ap.intervals["BATTERY_STATUS"])
    # GET_HOME_POSITION and REQUEST_MESSAGE(SYSTEM_TIME) are answered, not UNSUPPORTED
    result, out = command(ap, A.MAV_CMD_GET_HOME_POSITION)
    assert result == A.MAV_RESULT_ACCEPTED and "HOME_POSITION" in {m.get_type() for m in out}
    result, out = command(ap, A.MAV_CMD_REQUEST_MESSAGE, A.MAVLINK_MSG_ID_SYSTEM_TIME)
    assert result == A.MAV_RESULT_ACCEPTED and "SYSTEM_TIME" in {m.get_type() for m in out}


def test_do_set_mission_current(ap):
    result, out = command(ap, A.MAV_CMD_DO_SET_MISSION_CURRENT, 3)
    assert result == A.MAV_RESULT_ACCEPTED and ap.current_seq == 3
    assert [m.seq for m in out if m.get_type() == "MISSION_CURRENT"] == [3]
    assert command(ap, A.MAV_CMD_DO_SET_MISSION_CURRENT, 9)[0] == A.MAV_RESULT_DENIED and ap.current_seq == 3


def drive(ap, seconds, t0=0.0, dt=0.1):
    t = t0
    for _ in range(int(round(seconds / dt))):
        ap.step(t, dt)
        t += dt
    return t


def at(ap, e, n, tol):
    return math.hypot(ap.state.east_m - e, ap.state.north_m - n) <= tol


@pytest.mark.parametrize("how", ["reposition", "mission-item", "position-target", "position-velocity"])
def test_guided_goes_to_a_location_and_stops_there(ap, how):
    command(ap, A.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    command(ap, A.MAV_CMD_DO_SET_MODE, A.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, MODE_GUIDED)
    lat, lon = FRAME.enu2geodetic(30.0, 40.0)
    if how == "reposition":
        out = send(ap, GCS.command_int_encode(1, 1, A.MAV_FRAME_GLOBAL, A.MAV_CMD_DO_REPOSITION, 0, 0, -1, 0, 0, 0,
                                              int(lat * 1e7), int(lon * 1e7), 0))
        assert [m.result for m in out if m.get_type() == "COMMAND_ACK"] == [A.MAV_RESULT_ACCEPTED]
    elif how == "mission-item":   # MAVProxy's "guided LAT LON ALT"
        out = send(ap, GCS.mission_item_int_encode(1, 1, 0, A.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, A.MAV_CMD_NAV_WAYPOINT,
                                                   2, 0, 0, 0, 0, 0, int(lat * 1e7), int(lon * 1e7), 0))
        assert [m.type for m in out if m.get_type() == "MISSION_ACK"] == [A.MAV_MISSION_ACCEPTED]
    else:
        mask = 0x0DFC if how == "position-target" else 0x0DE4     # position only / position + velocity
        send(ap, GCS.set_position_target_global_int_encode(0, 1, 1, A.MAV_FRAME_GLOBAL_INT, mask, int(lat * 1e7),
                                                           int(lon * 1e7), 0, 1.0, 1.0, 0, 0, 0, 0, 0, 0))
    drive(ap, 60.0)          # no setpoint stream: a location target does not time out
    assert at(ap, 30.0, 40.0, ap.params["WP_RADIUS"] + 0.5) and ap.state.speed_mps < 0.05
    assert ("Reached destination" in [text for _, text in ap.statustexts])


def test_rtl_goes_home_and_loiter_holds(ap):
    command(ap, A.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    command(ap, A.MAV_CMD_DO_SET_MODE, A.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, MODE_GUIDED)
    ap._guided(90.0, 2.0, 0.0)
    drive(ap, 2.9)                                                   # off she goes, east
    assert ap.state.east_m > 3.0
    assert command(ap, A.MAV_CMD_DO_SET_MODE, A.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, MODE_RTL)[0] == A.MAV_RESULT_ACCEPTED
    drive(ap, 60.0, 3.0)
    assert at(ap, 0.0, 0.0, ap.params["WP_RADIUS"] + 0.5) and ap.state.speed_mps < 0.05
    spot = (ap.state.east_m, ap.state.north_m)
    assert command(ap, A.MAV_CMD_DO_SET_MODE, A.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, MODE_LOITER)[0] == A.MAV_RESULT_ACCEPTED
    drive(ap, 20.0, 63.0)
    assert at(ap, *spot, 0.5)
    assert command(ap, A.MAV_CMD_NAV_RETURN_TO_LAUNCH)[0] == A.MAV_RESULT_ACCEPTED and ap.mode == MODE_RTL


def test_a_long_statustext_from_a_companion_is_joined_and_every_chunk_routed_on(ap):
    comp = encoder(1, 191)
    text = "crossing-give-way with 257000002: alter to starboard; starboard 35 deg, CPA 62 m"
    routed = []
    for k, chunk in enumerate((text[:50], text[50:])):
        out = ap.handle(wire(comp.statustext_encode(6, chunk.encode(), 9, k), comp), 0, 1.0)
        routed += [m for link, m in out if link is None and m.get_type() == "STATUSTEXT"]
    assert [t for _, c, t in ap.received_texts if c == 191] == [text]
    assert [m.chunk_seq for m in routed] == [0, 1]


def test_autopilot_version_claims_what_it_serves_and_nothing_more(ap):
    result, out = command(ap, A.MAV_CMD_REQUEST_MESSAGE, A.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    (v,) = [m for m in out if m.get_type() == "AUTOPILOT_VERSION"]
    for cap in ("MISSION_INT", "MISSION_FLOAT", "COMMAND_INT", "MAVLINK2", "SET_POSITION_TARGET_GLOBAL_INT",
                "SET_POSITION_TARGET_LOCAL_NED", "SET_ATTITUDE_TARGET", "PARAM_ENCODE_C_CAST", "MISSION_FENCE",
                "MISSION_RALLY"):
        assert v.capabilities & getattr(A, f"MAV_PROTOCOL_CAPABILITY_{cap}"), cap
    for cap in ("FTP", "TERRAIN"):
        assert not v.capabilities & getattr(A, f"MAV_PROTOCOL_CAPABILITY_{cap}"), cap


def upload(ap, mtype, items):
    """Upload items of a mission type as a ground station does; the final MISSION_ACK."""
    out = send(ap, GCS.mission_count_encode(1, 1, len(items), mtype))
    for k, it in enumerate(items):
        asked = [m for m in out if m.get_type() == "MISSION_REQUEST_INT"]
        assert [(m.seq, m.mission_type) for m in asked] == [(k, mtype)]
        out = send(ap, it)
    (ack,) = [m for m in out if m.get_type() == "MISSION_ACK"]
    return ack


def download(ap, mtype):
    (count,) = send(ap, GCS.mission_request_list_encode(1, 1, mtype))
    assert count.mission_type == mtype
    return [send(ap, GCS.mission_request_int_encode(1, 1, k, mtype))[0] for k in range(count.count)]


def fence_square(half_m=50.0):
    """An inclusion square of 2 x half_m round the start, as QGroundControl uploads it."""
    corners = [(-half_m, -half_m), (half_m, -half_m), (half_m, half_m), (-half_m, half_m)]
    items = []
    for k, (e, n) in enumerate(corners):
        lat, lon = FRAME.enu2geodetic(e, n)
        items.append(GCS.mission_item_int_encode(1, 1, k, A.MAV_FRAME_GLOBAL, A.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                                                 0, 1, 4, 0, 0, 0, int(round(lat * 1e7)), int(round(lon * 1e7)), 0.0,
                                                 A.MAV_MISSION_TYPE_FENCE))
    return items


def test_fence_and_rally_items_upload_download_and_clear_by_type(ap):
    lat, lon = FRAME.enu2geodetic(10.0, -20.0)
    rally = [GCS.mission_item_int_encode(1, 1, 0, A.MAV_FRAME_GLOBAL_RELATIVE_ALT, A.MAV_CMD_NAV_RALLY_POINT, 0, 1,
                                         0, 0, 0, 0, int(lat * 1e7), int(lon * 1e7), 5.0, A.MAV_MISSION_TYPE_RALLY)]
    mission_before = list(ap.mission)
    assert upload(ap, A.MAV_MISSION_TYPE_FENCE, fence_square()).type == A.MAV_MISSION_ACCEPTED
    assert upload(ap, A.MAV_MISSION_TYPE_RALLY, rally).type == A.MAV_MISSION_ACCEPTED
    got = download(ap, A.MAV_MISSION_TYPE_FENCE)
    assert [(m.seq, m.command, m.x, m.y, m.param1, m.mission_type) for m in got] == [
        (m.seq, m.command, m.x, m.y, m.param1, m.mission_type) for m in fence_square()]
    (r,) = download(ap, A.MAV_MISSION_TYPE_RALLY)
    assert (r.command, r.x, r.y, r.z, r.mission_type) == (A.MAV_CMD_NAV_RALLY_POINT, rally[0].x, rally[0].y, 5.0, 2)
    assert ap.mission == mission_before          # the mission is a store of its own
    (ack,) = send(ap, GCS.mission_clear_all_encode(1, 1, A.MAV_MISSION_TYPE_FENCE))
    assert ack.type == A.MAV_MISSION_ACCEPTED and ack.mission_type == A.MAV_MISSION_TYPE_FENCE
    assert download(ap, A.MAV_MISSION_TYPE_FENCE) == [] and len(download(ap, A.MAV_MISSION_TYPE_RALLY)) == 1
    # a polygon whose vertex count does not match its items is refused, and says why
    bad = fence_square()[:3]
    assert upload(ap, A.MAV_MISSION_TYPE_FENCE, bad).type == A.MAV_MISSION_INVALID
    assert any("polygon of 4 vertices" in x for _, x in ap.statustexts)


@pytest.mark.parametrize("action, mode", [(1, MODE_RTL), (2, MODE_HOLD), (0, MODE_GUIDED)])
def test_a_fence_breach_is_reported_and_acted_on_by_fence_action(ap, action, mode):
    assert upload(ap, A.MAV_MISSION_TYPE_FENCE, fence_square(30.0)).type == A.MAV_MISSION_ACCEPTED
    for name, value in (("FENCE_ENABLE", 1), ("FENCE_ACTION", action)):
        send(ap, GCS.param_set_encode(1, 1, name.encode(), value, A.MAV_PARAM_TYPE_INT8))
    guided(ap)
    out, t = [], 0.0
    for _ in range(300):   # 30 s due east at 2 m/s: out of the 30 m square at about 15 s
        if ap.mode == MODE_GUIDED:
            send(ap, GCS.set_position_target_global_int_encode(0, 1, 1, A.MAV_FRAME_GLOBAL_INT, 0x09C7, 0, 0, 0,
                                                               0.0, 2.0, 0, 0, 0, 0, math.radians(90.0), 0), t)
        out.extend(m for _, m in ap.step(t, 0.1))
        out.extend(m for _, m in ap.telemetry(t))
        t += 0.1
    assert ap.fence_breach_count == 1 and ap.mode == mode
    assert any("Fence breach" in x for _, x in ap.statustexts)
    status = [m for m in out if m.get_type() == "FENCE_STATUS"]
    assert status[0].breach_count == 0 and status[-1].breach_count == 1 and status[-1].breach_type == A.FENCE_BREACH_BOUNDARY
    health = [bool(m.onboard_control_sensors_health & A.MAV_SYS_STATUS_GEOFENCE) for m in out
              if m.get_type() == "SYS_STATUS"]
    assert health[0] and not all(health)       # healthy, then unhealthy while breached
    if action == 1:   # RTL: home is inside, and on the way back in the breach clears
        run(ap, 30.0, t)
        assert not ap.fence_breached and math.hypot(ap.state.east_m, ap.state.north_m) <= ap.params["WP_RADIUS"]
    else:             # held outside, or sailing on (report only): still breached
        assert ap.fence_breached and not health[-1]


def test_a_ping_request_is_answered_to_its_sender(ap):
    (reply,) = send(ap, GCS.ping_encode(123456, 7, 0, 0))
    assert reply.get_type() == "PING" and (reply.time_usec, reply.seq) == (123456, 7)
    assert (reply.target_system, reply.target_component) == (255, 190)
    assert send(ap, GCS.ping_encode(123456, 8, 1, 1)) == []   # an answer to a ping of ours: nothing to say


def test_command_acks_are_addressed_to_the_sender_and_fence_enable_and_set_home_are_answered(ap):
    """Issue 31: the SITL's COMMAND_ACK carried target 0/0, and it refused MAVProxy's
    `fence enable` (DO_FENCE_ENABLE) and DO_SET_HOME. As Rover: the ack goes to its sender,
    DO_FENCE_ENABLE sets FENCE_ENABLE, DO_SET_HOME moves home (mission item 0) here or to a
    given place and says where in HOME_POSITION."""
    result, out = command(ap, A.MAV_CMD_DO_FENCE_ENABLE, 1)
    ack = next(m for m in out if m.get_type() == "COMMAND_ACK")
    assert (ack.target_system, ack.target_component) == (GCS.srcSystem, GCS.srcComponent)
    assert result == A.MAV_RESULT_ACCEPTED and ap.params["FENCE_ENABLE"] == 1.0
    assert command(ap, A.MAV_CMD_DO_FENCE_ENABLE, 0)[0] == A.MAV_RESULT_ACCEPTED and ap.params["FENCE_ENABLE"] == 0.0
    assert command(ap, A.MAV_CMD_DO_FENCE_ENABLE, 7)[0] == A.MAV_RESULT_DENIED
    lat, lon = FRAME.enu2geodetic(100.0, 200.0)
    result, out = command(ap, A.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0, lat, lon, 0)
    # (COMMAND_LONG carries them as float32: within a metre or two, as on the real wire)
    assert result == A.MAV_RESULT_ACCEPTED and ap.home_deg == pytest.approx((lat, lon), abs=2e-6)
    home = [m for m in out if m.get_type() == "HOME_POSITION"]
    assert home and home[0].latitude == pytest.approx(lat * 1e7, abs=20)
    assert ap.mission[0].x == pytest.approx(lat * 1e7, abs=20)
    assert command(ap, A.MAV_CMD_DO_SET_HOME, 1)[0] == A.MAV_RESULT_ACCEPTED     # here
    assert ap.home_deg == pytest.approx(FRAME.enu2geodetic(0.0, 0.0))
    assert command(ap, A.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0, 0.0, 0.0, 0)[0] == A.MAV_RESULT_DENIED


def test_reboot_is_refused_while_armed_and_otherwise_comes_back_disarmed_in_hold_from_time_zero(ap):
    """Issue 31: the SITL refused MAVProxy's `reboot`. As Rover: FAILED while armed; disarmed,
    the ack goes out first, then it comes back in HOLD, disarmed, with time_boot_ms and its
    packet sequence from 0, its mission kept."""
    assert command(ap, A.MAV_CMD_COMPONENT_ARM_DISARM, 1)[0] == A.MAV_RESULT_ACCEPTED
    assert command(ap, A.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1, t=50.0)[0] == A.MAV_RESULT_FAILED
    assert command(ap, A.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 2, t=50.0)[0] == A.MAV_RESULT_UNSUPPORTED
    assert command(ap, A.MAV_CMD_COMPONENT_ARM_DISARM, 0)[0] == A.MAV_RESULT_ACCEPTED
    missions = len(ap.mission)
    before = ap._stream("GLOBAL_POSITION_INT", 100.0).time_boot_ms
    result, _ = command(ap, A.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1, t=100.0)
    assert result == A.MAV_RESULT_ACCEPTED and ap.reboots == 1
    after = ap._stream("GLOBAL_POSITION_INT", 101.5).time_boot_ms
    assert before == 100_000 and after == 1_500
    assert not ap.armed and ap.mode == MODE_HOLD and len(ap.mission) == missions


def test_the_sitls_record_is_bounded_the_recent_past_whole_and_the_far_past_thinned(tmp_path, monkeypatch):
    """Issue 31: the SITL's in-memory record grew 8.7 MB a minute in a soak. Every list of it is
    bounded (``sitl_bridge.record.Thinned``): past its limit the older half keeps every second
    row; the first and the last rows stay, times stay in order, and the setpoint count is still
    every setpoint."""
    from sitl_bridge import record
    from sitl_bridge.record import Thinned

    rows = Thinned(max_rows=100)
    for k in range(10_000):
        rows.append(k)
    assert len(rows) <= 100 and rows[0] == 0 and rows[-1] == 9_999 and rows == sorted(rows)
    assert rows[-40:] == list(range(9_960, 10_000))          # the recent past whole
    assert rows.thinned == 10_000 - len(rows)

    monkeypatch.setattr(record, "MAX_ROWS", 50)
    from e2e import SHORT_RUN

    from sitl_bridge.cli import Sitl

    path = tmp_path / "short.toml"
    path.write_text(SHORT_RUN)
    sitl = Sitl(path)
    for _ in range(2000):                                 # 200 s simulated, tracks at 2 Hz: 400 rows each
        sitl.advance()
    rec = sitl.record()
    for v in rec["vessels"]:
        track = v["track"]
        assert len(track) <= 50 and track[0][0] < 1.0 and track[-1][0] == pytest.approx(200.0, abs=0.6)
        assert [r[0] for r in track] == sorted(r[0] for r in track)


def test_pause_and_continue_stop_her_in_auto_and_sail_on(ap):
    """Issue 31: DO_PAUSE_CONTINUE was refused. As Rover: in AUTO (or GUIDED) 0 stops her where
    she is, still in AUTO, and 1 goes on; in HOLD it fails."""
    assert command(ap, A.MAV_CMD_DO_PAUSE_CONTINUE, 0)[0] == A.MAV_RESULT_FAILED        # HOLD
    assert command(ap, A.MAV_CMD_COMPONENT_ARM_DISARM, 1)[0] == A.MAV_RESULT_ACCEPTED
    assert command(ap, A.MAV_CMD_MISSION_START)[0] == A.MAV_RESULT_ACCEPTED and ap.mode == MODE_AUTO
    _, t = run(ap, 5.0)
    assert ap.state.speed_mps > 1.0
    assert command(ap, A.MAV_CMD_DO_PAUSE_CONTINUE, 0, t=t)[0] == A.MAV_RESULT_ACCEPTED
    _, t = run(ap, 5.0, t)
    assert ap.state.speed_mps < 0.01 and ap.mode == MODE_AUTO
    assert command(ap, A.MAV_CMD_DO_PAUSE_CONTINUE, 1, t=t)[0] == A.MAV_RESULT_ACCEPTED
    run(ap, 3.0, t)
    assert ap.state.speed_mps > 1.0


def test_the_sitl_scenario_in_mission_files_is_one_the_sitl_sails():
    """Issue 30: mission_files/ had no scenario for usv-sitl. sitl_fairway.toml is one (docs/daemon.md
    runs it beside the daemon): one boat for the companion, traffic with MMSIs, a geodetic origin."""
    from pathlib import Path

    from sitl_bridge.cli import Sitl

    sitl = Sitl(Path(__file__).parent.parent / "mission_files" / "sitl_fairway.toml")
    assert sitl.boat_spec.name == "USV" and sitl.boat_spec.guidance == "mavlink"
    assert [s.spec.mmsi for s in sitl.traffic.ships] == [257000011, 257000012]
