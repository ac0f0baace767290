"""Is this own-ship fix one the boat could have sailed to? (a spoofed or jumping position)

A fix further from the last accepted one than the boat can have gone in the time between
them is refused: ``reach = (2 x the fastest speed in play + 1 m/s) x dt + SLACK_M``, where
the fastest speed is the larger of the two fixes' speeds over ground and the cruise speed,
doubled for a current and a wrong speed report, and ``SLACK_M`` (25 m) covers GNSS noise
and a fix that arrives late. A spoofed stream interleaved with the real one jumps on every
frame and is refused frame by frame.

A refused fix is not used, so the position goes stale and the daemon's failsafe stops the
boat after ``failsafe_s`` if nothing plausible follows. A real jump (GNSS back after an
outage, a moved antenna) is believed once ``CONFIRM`` fixes in a row agree with each
other: the new track is then the boat's.
"""

from __future__ import annotations

import math

from usv_guidance.kinematics import reach_m

SLACK_M = 25.0
SPEED_FACTOR = 2.0
SPEED_MARGIN_MPS = 1.0
CONFIRM = 5
EARTH_RADIUS_M = 6_371_008.8


def distance_m(lat1_deg: float, lon1_deg: float, lat2_deg: float, lon2_deg: float) -> float:
    """Great-circle distance, equirectangular: exact enough for metres to kilometres."""
    phi = math.radians(0.5 * (lat1_deg + lat2_deg))
    dn = math.radians(lat2_deg - lat1_deg)
    de = math.radians((lon2_deg - lon1_deg + 180.0) % 360.0 - 180.0) * math.cos(phi)
    return EARTH_RADIUS_M * math.hypot(de, dn)


class PositionGate:
    def __init__(self, cruise_speed_mps: float) -> None:
        self.cruise_speed_mps = cruise_speed_mps
        self.last: tuple[float, float, float, float] | None = None    # t_s, lat, lon, speed of the last accepted
        self._pending: list[tuple[float, float, float, float]] = []    # refused fixes that agree with each other
        self.last_jump_m = 0.0

    def reset(self) -> None:
        self.last = None
        self._pending.clear()

    def _reaches(self, a, t_s: float, lat: float, lon: float, speed: float) -> tuple[bool, float]:
        fastest = max(a[3], speed, self.cruise_speed_mps)
        reach = reach_m(fastest, max(0.0, t_s - a[0]), factor=SPEED_FACTOR, margin_mps=SPEED_MARGIN_MPS, slack_m=SLACK_M)
        d = distance_m(a[1], a[2], lat, lon)
        return d <= reach, d

    def check(self, t_s: float, lat_deg: float, lon_deg: float, speed_mps: float) -> str:
        """"ok" (use it), "jump" (refused) or "confirmed" (a jump now believed: use it)."""
        here = (t_s, lat_deg, lon_deg, speed_mps)
        if self.last is None:
            self.last = here
            return "ok"
        ok, d = self._reaches(self.last, t_s, lat_deg, lon_deg, speed_mps)
        if ok:
            self.last = here
            self._pending.clear()
            return "ok"
        self.last_jump_m = d
        if self._pending and not self._reaches(self._pending[-1], t_s, lat_deg, lon_deg, speed_mps)[0]:
            self._pending.clear()
        self._pending.append(here)
        if len(self._pending) < CONFIRM:
            return "jump"
        self.last = here
        self._pending.clear()
        return "confirmed"
