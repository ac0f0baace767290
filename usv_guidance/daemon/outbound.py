"""Setpoints and words out: the messages the daemon sends to the autopilot."""

from __future__ import annotations

import math

from usv_guidance.link.mav import MASK_VELOCITY_YAW, mavlink

SEVERITY = {"info": mavlink.MAV_SEVERITY_INFO, "notice": mavlink.MAV_SEVERITY_NOTICE,
            "warning": mavlink.MAV_SEVERITY_WARNING, "critical": mavlink.MAV_SEVERITY_CRITICAL}


def heartbeat(mav):
    return mav.heartbeat_encode(mavlink.MAV_TYPE_ONBOARD_CONTROLLER, mavlink.MAV_AUTOPILOT_INVALID, 0, 0,
                                mavlink.MAV_STATE_ACTIVE)


def velocity_setpoint(mav, time_boot_ms: int, target_system: int, target_component: int,
                      heading_deg: float, speed_mps: float):
    """SET_POSITION_TARGET_GLOBAL_INT with velocity + yaw (type_mask 0x09E7), NED, as Rover takes it."""
    rad = math.radians(heading_deg)
    return mav.set_position_target_global_int_encode(
        int(time_boot_ms) & 0xFFFFFFFF, target_system, target_component,
        mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, MASK_VELOCITY_YAW, 0, 0, 0.0,
        speed_mps * math.cos(rad), speed_mps * math.sin(rad), 0.0, 0.0, 0.0, 0.0,
        math.radians(((heading_deg + 180.0) % 360.0) - 180.0), 0.0)


def statustext(mav, text: str, severity: str = "info"):
    return mav.statustext_encode(SEVERITY[severity], text.encode("ascii", "replace")[:50])


STATUSTEXT_CHUNK = 50
MAX_CHUNKS = 5


def statustexts(mav, text: str, severity: str = "info", text_id: int = 1) -> list:
    """A text of any length as STATUSTEXTs: one message up to 50 characters; longer, MAVLink 2
    chunks (the same ``id``, ``chunk_seq`` 0, 1, ...), which MAVProxy and QGroundControl join
    again. A text that fills its last chunk exactly is closed by an empty one. At most
    ``MAX_CHUNKS`` chunks (250 characters)."""
    data = text.encode("ascii", "replace")[:STATUSTEXT_CHUNK * MAX_CHUNKS]
    if len(data) <= STATUSTEXT_CHUNK:
        return [statustext(mav, text, severity)]
    chunks = [data[k:k + STATUSTEXT_CHUNK] for k in range(0, len(data), STATUSTEXT_CHUNK)]
    if len(chunks[-1]) == STATUSTEXT_CHUNK and len(chunks) < MAX_CHUNKS:
        chunks.append(b"")
    return [mav.statustext_encode(SEVERITY[severity], c, text_id, k) for k, c in enumerate(chunks)]


def command_long(mav, target_system: int, target_component: int, command: int, *params: float):
    p = list(params) + [0.0] * (7 - len(params))
    return mav.command_long_encode(target_system, target_component, command, 0, *p)
