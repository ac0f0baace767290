"""MAVLink messages in -> small validated records for the core.

Every check that a message can fail has a reason name; the caller counts them.
A message that fails is ignored whole (never half-used), and nothing here raises
on a bad value: NaN, out-of-range and "unknown" sentinels are reasons, not errors.

Sentinels (MAVLink common.xml): GLOBAL_POSITION_INT.hdg = 65535 unknown, lat =
lon = 0 no fix; AIS_VESSEL lat 91 deg / lon 181 deg not available (the AIS
convention), COG or heading 36000 cdeg unknown, velocity 65535 cm/s unknown, and
the VALID_COG / VALID_VELOCITY / VALID_DIMENSIONS flags.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from usv_guidance.ais import AisPosition, AisStatic
from usv_guidance.link.mav import is_autopilot_heartbeat, mavlink

KNOWN_AUTOPILOT_TYPES = {mavlink.MAV_TYPE_SURFACE_BOAT, mavlink.MAV_TYPE_GROUND_ROVER}


class Rejected(Exception):
    """A message that cannot be used; ``reason`` names why (for the counters)."""

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


@dataclass(frozen=True)
class OwnFix:
    time_boot_ms: int
    lat_deg: float
    lon_deg: float
    heading_deg: float | None     # None when the autopilot does not know it
    speed_mps: float
    cog_deg: float | None


@dataclass(frozen=True)
class AutopilotBeat:
    system: int
    component: int
    vehicle_type: int
    armed: bool
    custom_mode: int


def _finite(*values) -> bool:
    return all(isinstance(v, (int, float)) and math.isfinite(v) for v in values)


def own_fix(msg) -> OwnFix:
    """GLOBAL_POSITION_INT -> OwnFix (raises Rejected)."""
    if not _finite(msg.lat, msg.lon, msg.vx, msg.vy, msg.hdg, msg.time_boot_ms):
        raise Rejected("non-finite")
    if msg.lat == 0 and msg.lon == 0:
        raise Rejected("no-fix")
    lat, lon = msg.lat / 1e7, msg.lon / 1e7
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
        raise Rejected("position-out-of-range")
    vn, ve = msg.vx / 100.0, msg.vy / 100.0  # cm/s, NED
    speed = math.hypot(vn, ve)
    if speed > 50.0:  # 100 kn: not a surface vessel
        raise Rejected("speed-out-of-range")
    cog = math.degrees(math.atan2(ve, vn)) % 360.0 if speed > 0.05 else None
    heading = None if msg.hdg == 65535 or not 0 <= msg.hdg < 36000 else msg.hdg / 100.0
    return OwnFix(int(msg.time_boot_ms), lat, lon, heading, speed, cog)


def ais_vessel(msg) -> tuple[AisPosition, AisStatic | None, float]:
    """AIS_VESSEL -> (position, static data or None, seconds since that report), as the NMEA
    decoder gives them, so that both sources feed the tracker the same way (raises Rejected)."""
    if not _finite(msg.lat, msg.lon, msg.COG, msg.heading, msg.velocity, msg.tslc, msg.MMSI):
        raise Rejected("non-finite")
    if not 0 < msg.MMSI <= 999_999_999:
        raise Rejected("bad-mmsi")
    lat, lon = msg.lat / 1e7, msg.lon / 1e7
    if lat == 91.0 or lon == 181.0:
        raise Rejected("position-not-available")
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
        raise Rejected("position-out-of-range")
    flags = msg.flags
    cog = msg.COG / 100.0 if (flags & mavlink.AIS_FLAGS_VALID_COG) and 0 <= msg.COG < 36000 else None
    sog = msg.velocity / 100.0 if (flags & mavlink.AIS_FLAGS_VALID_VELOCITY) and msg.velocity != 65535 else None
    if sog is not None and sog > 60.0:
        raise Rejected("speed-out-of-range")
    heading = msg.heading / 100.0 if 0 <= msg.heading < 36000 else None
    static = None
    if flags & mavlink.AIS_FLAGS_VALID_DIMENSIONS:
        name = msg.name.decode("ascii", "replace") if isinstance(msg.name, bytes) else str(msg.name)
        static = AisStatic(int(msg.MMSI), name.strip("\x00 @") or None,
                           float(msg.dimension_bow + msg.dimension_stern) or None,
                           float(msg.dimension_port + msg.dimension_starboard) or None, int(msg.type) or None, 0)
    rot = (msg.turn_rate / 10.0 if (flags & mavlink.AIS_FLAGS_VALID_TURN_RATE)
           and not (flags & mavlink.AIS_FLAGS_TURN_RATE_SIGN_ONLY) else None)   # ddeg/s; sign only: no rate
    return AisPosition(int(msg.MMSI), lat, lon, cog, sog, heading, 0, rot), static, float(msg.tslc)


def autopilot_beat(msg) -> AutopilotBeat | None:
    """HEARTBEAT -> AutopilotBeat when it comes from a vehicle autopilot, else None."""
    if not is_autopilot_heartbeat(msg):
        return None
    armed = bool(msg.base_mode & mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
    return AutopilotBeat(msg.get_srcSystem(), msg.get_srcComponent(), msg.type, armed, int(msg.custom_mode))
