"""Helpers for MAVLink tests: encode as an autopilot would, decode as the wire would."""

from __future__ import annotations

import math

from usv_guidance.link.mav import MODE_GUIDED, encoder, mavlink
from usv_guidance.geo import LocalFrame

AP = encoder(1, 1)          # the autopilot
GCS = encoder(255, 190)     # a ground station
ORIGIN = (59.9, 10.7)
FRAME = LocalFrame(*ORIGIN)


def wire(msg, mav=AP):
    """Pack with ``mav`` and parse the bytes back, as a receiver sees the message."""
    data = msg.pack(mav)
    msgs = encoder(0, 0).parse_buffer(data)
    assert msgs and len(msgs) == 1
    return msgs[0]


def heartbeat(armed=True, mode=MODE_GUIDED, mav=AP):
    base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (mavlink.MAV_MODE_FLAG_SAFETY_ARMED if armed else 0)
    return wire(mav.heartbeat_encode(mavlink.MAV_TYPE_SURFACE_BOAT, mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA, base, mode,
                                     mavlink.MAV_STATE_ACTIVE), mav)


def position(t_s, east_m, north_m, heading_deg, speed_mps, mav=AP):
    lat, lon = FRAME.enu2geodetic(east_m, north_m)
    rad = math.radians(heading_deg)
    return wire(mav.global_position_int_encode(int(t_s * 1000), int(round(lat * 1e7)), int(round(lon * 1e7)), 0, 0,
                                               int(round(speed_mps * math.cos(rad) * 100)),
                                               int(round(speed_mps * math.sin(rad) * 100)), 0,
                                               int(round(heading_deg * 100)) % 36000), mav)


def ais(mmsi, east_m, north_m, cog_deg, sog_mps, mav=AP, *, tslc=0, flags=None, lat7=None, velocity=None):
    lat, lon = FRAME.enu2geodetic(east_m, north_m)
    if flags is None:
        flags = (mavlink.AIS_FLAGS_VALID_COG | mavlink.AIS_FLAGS_VALID_VELOCITY | mavlink.AIS_FLAGS_VALID_DIMENSIONS)
    return wire(mav.ais_vessel_encode(mmsi, int(round(lat * 1e7)) if lat7 is None else lat7, int(round(lon * 1e7)),
                                      int(round(cog_deg * 100)) % 36000, int(round(cog_deg * 100)) % 36000,
                                      int(round(sog_mps * 100)) if velocity is None else velocity, 0, 0, 70, 30, 10, 4,
                                      4, b"", b"SHIP", tslc, flags), mav)


def texts(out):
    """The STATUSTEXTs sent, long ones joined from their MAVLink 2 chunks (as MAVProxy joins them)."""
    joined, pending = [], {}
    for _, m in out:
        if m.get_type() != "STATUSTEXT":
            continue
        text = m.text.decode() if isinstance(m.text, bytes) else m.text
        if m.id == 0:
            joined.append(text)
            continue
        pending.setdefault(m.id, []).append(text)
        if len(text) < 50:
            joined.append("".join(pending.pop(m.id)))
    return joined
