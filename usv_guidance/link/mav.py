"""pymavlink, always in MAVLink 2 (AIS_VESSEL, id 301, does not exist in MAVLink 1).

Import ``mavutil`` and ``mavlink`` from here, never from pymavlink directly, so
that the protocol version is set before pymavlink loads its dialect.
"""

from __future__ import annotations

import os

os.environ.setdefault("MAVLINK20", "1")
os.environ.setdefault("MAVLINK_DIALECT", "ardupilotmega")

from pymavlink import mavutil  # noqa: E402
from pymavlink.dialects.v20 import ardupilotmega as mavlink  # noqa: E402

# ArduPilot Rover custom modes (boat frame)
MODE_MANUAL = 0
MODE_HOLD = 4
MODE_LOITER = 5
MODE_AUTO = 10
MODE_RTL = 11
MODE_SMART_RTL = 12
MODE_GUIDED = 15
MODE_NAMES = {MODE_MANUAL: "MANUAL", MODE_HOLD: "HOLD", MODE_LOITER: "LOITER", MODE_AUTO: "AUTO", MODE_RTL: "RTL",
              MODE_SMART_RTL: "SMART_RTL", MODE_GUIDED: "GUIDED"}

#: SET_POSITION_TARGET_* type masks as ArduPilot Rover takes them
MASK_VELOCITY_YAW = 0x09E7       # use vx, vy and yaw: heading from yaw, speed from |v|
MASK_VELOCITY_ONLY = 0x0DE7      # use vx, vy: heading from the velocity


def is_autopilot_heartbeat(msg) -> bool:
    """A HEARTBEAT from a vehicle's autopilot: not a ground station's, not a companion's, not a
    component's that says it has no autopilot (a camera, a gimbal)."""
    return msg.autopilot != mavlink.MAV_AUTOPILOT_INVALID and msg.type not in (
        mavlink.MAV_TYPE_GCS, mavlink.MAV_TYPE_ONBOARD_CONTROLLER)


def would_serve(pinned_system: int | None, system: int, vehicle_type: int) -> bool:
    """Whether the daemon serves an autopilot's heartbeat: the pinned system's, or before a pin
    a surface boat's (MAV_TYPE_SURFACE_BOAT, as ArduPilot Rover in boat frame reports itself).
    The one rule of the core (``daemon.links.AutopilotLink``) and the UDP transport's peer."""
    if pinned_system is None:
        return vehicle_type == mavlink.MAV_TYPE_SURFACE_BOAT
    return system == pinned_system


def encoder(source_system: int, source_component: int) -> "mavlink.MAVLink":
    """A MAVLink 2 encoder/decoder not bound to any file (for tests and for parsing bytes)."""
    mav = mavlink.MAVLink(None, srcSystem=source_system, srcComponent=source_component)
    mav.robust_parsing = True
    return mav


def pack(mav: "mavlink.MAVLink", msg) -> bytes:
    return msg.pack(mav)


def param_name(param_id) -> str:
    """A PARAM_* message's ``param_id`` as text: up to 16 characters, NUL-padded (pymavlink
    gives bytes or str, depending on the version)."""
    text = param_id.decode("ascii", "replace") if isinstance(param_id, (bytes, bytearray)) else str(param_id)
    return text.split("\x00", 1)[0].strip()


class LinkSequencer:
    """Per-link MAVLink sequence numbers.

    A receiver counts lost packets from the gaps in the sequence numbers of each sender;
    pymavlink's ``msg.pack(mav)`` alone leaves them all 0 (a ground station then reports
    ~99.6 % loss). Each link counts 0..255 on its own, as ArduPilot does per channel, so a
    packet broadcast on two links is numbered for each."""

    def __init__(self, n_links: int) -> None:
        self.seq = [0] * n_links

    def pack(self, mav: "mavlink.MAVLink", msg, link: int) -> bytes:
        mav.seq = self.seq[link]
        data = msg.pack(mav)
        self.seq[link] = (self.seq[link] + 1) % 256
        return data


class StatusTextJoiner:
    """Joins MAVLink 2 STATUSTEXT chunks (the same ``id``, ``chunk_seq`` 0, 1, ...) back into
    one text, as MAVProxy and QGroundControl do; a text with ``id`` 0 is whole already."""

    CHUNK = 50

    def __init__(self) -> None:
        self._parts: dict[tuple[int, int, int], dict[int, str]] = {}

    def feed(self, msg) -> str | None:
        """The whole text once its last (shorter) chunk has come, else None."""
        text = msg.text if isinstance(msg.text, str) else msg.text.decode("ascii", "replace")
        text_id = getattr(msg, "id", 0)
        if not text_id:
            return text
        key = (msg.get_srcSystem(), msg.get_srcComponent(), text_id)
        parts = self._parts.setdefault(key, {})
        parts[int(getattr(msg, "chunk_seq", 0))] = text
        if len(text) >= self.CHUNK:
            return None
        del self._parts[key]
        return "".join(parts[k] for k in sorted(parts))


__all__ = ["mavutil", "mavlink", "encoder", "pack", "LinkSequencer", "StatusTextJoiner"]
