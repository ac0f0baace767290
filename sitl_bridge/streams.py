"""The SITL's telemetry streams, as ArduPilot Rover's: default intervals, message ids, and
REQUEST_DATA_STREAM's groups (Rover's SRn_ parameters)."""

from __future__ import annotations

from usv_guidance.link.mav import mavlink

#: default stream intervals (s), by message name
DEFAULT_INTERVALS = {
    "HEARTBEAT": 1.0, "SYS_STATUS": 1.0, "GPS_RAW_INT": 1.0, "GLOBAL_POSITION_INT": 0.2, "ATTITUDE": 0.25,
    "VFR_HUD": 0.5, "HOME_POSITION": 5.0, "MISSION_CURRENT": 1.0, "NAV_CONTROLLER_OUTPUT": 0.5,
    "BATTERY_STATUS": 1.0, "SYSTEM_TIME": 1.0, "EKF_STATUS_REPORT": 1.0, "POSITION_TARGET_GLOBAL_INT": 0.5,
    "FENCE_STATUS": 1.0,   # only while FENCE_ENABLE, as ArduPilot
}
STREAM_IDS = {getattr(mavlink, f"MAVLINK_MSG_ID_{name}"): name for name in DEFAULT_INTERVALS}
#: REQUEST_DATA_STREAM's groups, as ArduPilot maps its SRn_ parameters
DATA_STREAMS = {
    mavlink.MAV_DATA_STREAM_EXTENDED_STATUS: ("SYS_STATUS", "GPS_RAW_INT", "MISSION_CURRENT", "NAV_CONTROLLER_OUTPUT",
                                              "POSITION_TARGET_GLOBAL_INT", "FENCE_STATUS"),
    mavlink.MAV_DATA_STREAM_POSITION: ("GLOBAL_POSITION_INT",),
    mavlink.MAV_DATA_STREAM_EXTRA1: ("ATTITUDE",),
    mavlink.MAV_DATA_STREAM_EXTRA2: ("VFR_HUD",),
    mavlink.MAV_DATA_STREAM_EXTRA3: ("SYSTEM_TIME", "BATTERY_STATUS", "EKF_STATUS_REPORT"),
}
