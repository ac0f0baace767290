"""Radar (ARPA) targets from NMEA 0183: ``$--TTM`` and ``$--TLL`` sentences in, contacts out (pynmea2).

``RadarDecoder.feed(line)`` takes one line as a radar, an NMEA multiplexer or a recording
gives it, and returns what it carries:

* ``RadarContact`` from TTM (tracked target message: the target's range and bearing from
  the own ship, its course and speed, the radar's CPA/TCPA, status) and TLL (target
  latitude and longitude);
* ``OwnPosition`` from the own ship's GNSS sentences (RMC, GGA, GLL) -- a radar's output, or a
  recording of one, carries them, and a TTM's range and bearing mean nothing without them. The
  daemon takes its own position from the autopilot instead (``GLOBAL_POSITION_INT``) and counts
  these as unused.

Like ``ais.AisDecoder`` it accepts NMEA 4.0 tag blocks and any talker (``RA``, ``II``, ``GP``...),
and drops -- and counts, by reason in ``dropped`` -- what it cannot use: no or a bad
checksum, sentences of other kinds, fields that do not parse, and a target without a range
or a position. Units are converted to SI here, once: TTM's distance unit (``N`` nautical
miles, ``K`` kilometres, ``S`` statute miles) gives the range in metres and its speed (the
same unit per hour) in m/s.

Choices a seaman would expect:

* **status** ``T`` (tracking) is a measurement; ``Q`` (query: the radar is still acquiring)
  gives the position only -- an ARPA's course and speed are not to be trusted in its first
  minute (IMO MSC.192(79) 5.25.4.1: the trend within one minute, the prediction within
  three); ``L`` (lost) is no measurement at all: the track is not updated, it coasts and
  expires (``fusion.RADAR_TIMEOUT_S``) -- a target the radar lost in the clutter may still be
  there, so it is still avoided until then;
* **relative bearing** (``R``) is turned into a true one with the own heading, and a
  **relative course and speed** (``R``: the relative motion) into a true motion by adding the
  own ship's velocity -- both at the sentence's time;
* **accuracy** (``RadarParams``): MSC.192(79) 5.25.4.7 asks an ARPA for range within 50 m or
  1 % of the range and bearing within 2 deg, true course within 5 deg and true speed within
  0.5 kn or 1 %, each at 95 %. Half of each is taken as one standard deviation. A target 2 km
  off is thus known to about 40 m, tenfold worse than an AIS position -- which source wins for
  a vessel seen by both is ``fusion``'s matter.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

import pynmea2

from usv_guidance.geometry import bearing_deg
from usv_guidance.units import KNOT_MPS, NM_M

# TTM's distance units and the metres each is; its speed is the same unit per hour
DISTANCE_UNITS_M = {"N": NM_M, "K": 1000.0, "S": 1609.344}
STATUSES = {"T": "tracking", "Q": "acquiring", "L": "lost"}
OWN_POSITION = ("RMC", "GGA", "GLL")


@dataclass(frozen=True)
class RadarParams:
    """An ARPA's accuracy, one standard deviation: half of IMO MSC.192(79) 5.25.4.7's 95 % values."""

    range_sigma_m: float = 25.0          # 50 m ...
    range_sigma_fraction: float = 0.005  # ... or 1 % of the range, whichever is more
    bearing_sigma_deg: float = 1.0       # 2 deg
    course_sigma_deg: float = 2.5        # true course 5 deg
    speed_sigma_mps: float = 0.25 * KNOT_MPS   # true speed 0.5 kn (1 % of the speed is more only above 50 kn)

    def position_sigma_m(self, range_m: float) -> float:
        """A TTM position's standard deviation at ``range_m``, the worse of along and across the bearing."""
        along = max(self.range_sigma_m, self.range_sigma_fraction * range_m)
        across = range_m * math.radians(self.bearing_sigma_deg)
        return max(along, across)


@dataclass(frozen=True)
class RadarContact:
    """One target of a radar's ARPA, as one sentence says it (SI, degrees true where ``*_true``)."""

    target: int                      # the radar's target number (TTM/TLL field 1): its identity
    sentence: str                    # "TTM" | "TLL"
    status: str                      # "T" tracking, "Q" acquiring, "L" lost
    utc_s: float | None = None       # seconds into the UTC day the radar measured it, if it says
    range_m: float | None = None     # TTM: from the own ship
    bearing_deg: float | None = None
    bearing_true: bool = True        # False: relative to the own heading
    speed_mps: float | None = None
    course_deg: float | None = None
    course_true: bool = True         # False: the relative motion
    cpa_m: float | None = None       # the radar's own CPA/TCPA (not used for decisions: the planner's own)
    tcpa_s: float | None = None
    lat_deg: float | None = None     # TLL
    lon_deg: float | None = None
    name: str | None = None


@dataclass(frozen=True)
class OwnPosition:
    """The own ship's position from a GNSS sentence (RMC, GGA, GLL) beside the radar's."""

    lat_deg: float
    lon_deg: float
    utc_s: float | None = None
    cog_deg: float | None = None     # RMC only
    sog_mps: float | None = None
    sentence: str = ""


def _num(v) -> float | None:
    if v is None or v == "":
        return None
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def utc_s_of_day(t) -> float | None:
    """pynmea2's ``datetime.time`` as seconds into the UTC day."""
    if t is None or not hasattr(t, "hour"):
        return None
    return t.hour * 3600.0 + t.minute * 60.0 + t.second + t.microsecond * 1e-6


def _latlon(msg) -> tuple[float, float] | None:
    """(lat, lon) of a sentence with ``lat``/``lat_dir``/``lon``/``lon_dir`` (ddmm.mmmm), or None."""
    try:
        lat = pynmea2.nmea_utils.dm_to_sd(msg.lat) * (-1.0 if msg.lat_dir == "S" else 1.0)
        lon = pynmea2.nmea_utils.dm_to_sd(msg.lon) * (-1.0 if msg.lon_dir == "W" else 1.0)
    except (ValueError, TypeError, AttributeError):
        return None
    if not msg.lat or not msg.lon or not (math.isfinite(lat) and math.isfinite(lon)):
        return None
    if abs(lat) > 90.0 or abs(lon) > 180.0 or msg.lat_dir not in ("N", "S") or msg.lon_dir not in ("E", "W"):
        return None
    return lat, lon


def _angle(v) -> float | None:
    a = _num(v)
    return None if a is None or not -360.0 <= a <= 720.0 else a % 360.0


class RadarDecoder:
    """NMEA lines in, ``RadarContact`` and ``OwnPosition`` out; ``dropped`` and ``counts`` say what it did."""

    def __init__(self) -> None:
        self.dropped: Counter = Counter()
        self.counts: Counter = Counter()

    def feed(self, line: str | bytes) -> list:
        if isinstance(line, bytes):
            line = line.decode("ascii", "replace")
        line = line.strip()
        if not line:
            return []
        start = line.find("$")
        if start == -1:
            self.dropped["not-nmea"] += 1
            return []
        line = line[start:]                         # past a tag block (\s:...*hh\) or junk before it
        if "*" not in line:
            self.dropped["no-checksum"] += 1
            return []
        try:
            msg = pynmea2.parse(line, check=True)
        except pynmea2.ChecksumError:
            self.dropped["bad-checksum"] += 1
            return []
        except (pynmea2.ParseError, ValueError, TypeError, AttributeError, IndexError):
            self.dropped["junk"] += 1
            return []
        kind = getattr(msg, "sentence_type", "")
        try:
            out = self._decode(kind, msg)
        except (ValueError, TypeError, AttributeError, IndexError):   # a field pynmea2 cannot convert
            self.dropped[f"{kind}:bad-field"] += 1
            return []
        if out is None:
            return []
        self.counts[kind] += 1
        return [out]

    def _decode(self, kind: str, msg):
        if kind == "TTM":
            return self._ttm(msg)
        if kind == "TLL":
            return self._tll(msg)
        if kind in OWN_POSITION:
            return self._own(kind, msg)
        self.dropped[f"sentence-{kind or '?'}"] += 1
        return None

    def _status(self, kind: str, status) -> str | None:
        s = (status or "T").strip().upper() or "T"      # no status: NMEA 0183 before 3.0 sends tracked targets only
        if s not in STATUSES:
            self.dropped[f"{kind}:unknown-status"] += 1
            return None
        return s

    def _ttm(self, msg) -> RadarContact | None:
        status = self._status("TTM", msg.status)
        unit = (msg.dist_unit or "N").strip().upper() or "N"
        if status is None:
            return None
        if unit not in DISTANCE_UNITS_M:
            self.dropped["TTM:unknown-unit"] += 1
            return None
        metres = DISTANCE_UNITS_M[unit]
        dist, brg = _num(msg.distance), _angle(msg.bearing)
        if dist is None or brg is None or dist < 0.0:
            self.dropped["TTM:no-range-or-bearing"] += 1
            return None
        speed, course = _num(msg.speed), _angle(msg.cog)
        speed_mps = None if speed is None or speed < 0.0 else speed * metres / 3600.0
        cpa, tcpa = _num(msg.dist_cpa), _num(msg.time_cpa)
        return RadarContact(int(msg.target_number), "TTM", status, utc_s_of_day(msg.timestamp), dist * metres, brg,
                            (msg.brg_ref or "T").upper() != "R", speed_mps, course if speed_mps is not None else None,
                            (msg.cog_unit or "T").upper() != "R", None if cpa is None else cpa * metres,
                            None if tcpa is None else tcpa * 60.0, name=(msg.name or "").strip() or None)

    def _tll(self, msg) -> RadarContact | None:
        status = self._status("TLL", msg.target_status)
        if status is None:
            return None
        where = _latlon(msg)
        if where is None:
            self.dropped["TLL:no-position"] += 1
            return None
        return RadarContact(int(msg.target_number), "TLL", status, utc_s_of_day(msg.timestamp), lat_deg=where[0],
                            lon_deg=where[1], name=(msg.target_name or "").strip() or None)

    def _own(self, kind: str, msg) -> OwnPosition | None:
        if kind == "RMC" and (msg.status or "").upper() != "A":       # V: the receiver has no fix
            self.dropped["RMC:no-fix"] += 1
            return None
        if kind == "GGA" and not _num(msg.gps_qual):
            self.dropped["GGA:no-fix"] += 1
            return None
        if kind == "GLL" and (getattr(msg, "status", "A") or "A").upper() != "A":
            self.dropped["GLL:no-fix"] += 1
            return None
        where = _latlon(msg)
        if where is None:
            self.dropped[f"{kind}:no-position"] += 1
            return None
        cog = sog = None
        if kind == "RMC":
            knots = _num(msg.spd_over_grnd)
            sog = None if knots is None else knots * KNOT_MPS
            cog = _angle(msg.true_course)
        return OwnPosition(where[0], where[1], utc_s_of_day(msg.timestamp), cog, sog, kind)


@dataclass(frozen=True)
class OwnAt:
    """The own ship at a contact's time, in the local frame: what a TTM is measured from."""

    east_m: float
    north_m: float
    heading_deg: float
    ve_mps: float = 0.0
    vn_mps: float = 0.0


def contact_position_m(c: RadarContact, own: OwnAt | None, frame) -> tuple[float, float] | None:
    """Where a contact puts the target (east_m, north_m) in ``frame``: TTM's range and bearing
    from ``own`` (None: the own ship is not known, and a TTM says nothing), TLL's lat/lon."""
    if c.sentence == "TLL":
        return frame.geodetic2enu(c.lat_deg, c.lon_deg)
    if own is None:
        return None
    brg = c.bearing_deg if c.bearing_true else (c.bearing_deg + own.heading_deg) % 360.0
    rad = math.radians(brg)
    return own.east_m + c.range_m * math.sin(rad), own.north_m + c.range_m * math.cos(rad)


def contact_velocity(c: RadarContact, own: OwnAt | None) -> tuple[float | None, float | None]:
    """The target's true course and speed (deg, m/s), or (None, None) when the contact gives none
    to trust: a TLL, an acquiring target, or a relative motion without the own ship's."""
    if c.sentence != "TTM" or c.status != "T" or c.speed_mps is None or c.course_deg is None:
        return None, None
    rad = math.radians(c.course_deg)
    ve, vn = c.speed_mps * math.sin(rad), c.speed_mps * math.cos(rad)
    if not c.course_true:
        if own is None:
            return None, None
        ve, vn = ve + own.ve_mps, vn + own.vn_mps
    speed = math.hypot(ve, vn)
    return (float(bearing_deg(ve, vn)) if speed > 1e-6 else 0.0), speed


def contact_sigma_m(c: RadarContact, params: RadarParams, own: OwnAt | None, position_m) -> float:
    """One standard deviation of the contact's position: TTM's at its range; TLL's at the range
    from ``own`` if known (the radar measured it from there), else the radar's floor."""
    if c.range_m is not None:
        return params.position_sigma_m(c.range_m)
    if own is not None and position_m is not None:
        return params.position_sigma_m(math.hypot(position_m[0] - own.east_m, position_m[1] - own.north_m))
    return params.range_sigma_m


# --- sentences out: what a radar sends (the SITL's --radar-out, the tests) -----------------------
def _hhmmss(utc_s: float | None) -> str:
    if utc_s is None:
        return ""
    t = utc_s % 86400.0
    h, rest = divmod(t, 3600.0)
    m, sec = divmod(rest, 60.0)
    return f"{int(h):02d}{int(m):02d}{sec:05.2f}"


def _dm(value_deg: float, degree_digits: int) -> str:
    a = abs(value_deg)
    d = int(a)
    return f"{d:0{degree_digits}d}{(a - d) * 60.0:07.4f}"


def encode_ttm(target: int, range_m: float, bearing_deg: float, speed_mps: float | None, course_deg: float | None,
               utc_s: float | None = None, status: str = "T", name: str = "", talker: str = "RA") -> str:
    """A TTM sentence in nautical miles and knots, true bearing and course (as most radars send it)."""
    fields = (f"{target:02d}", f"{range_m / NM_M:.3f}", f"{bearing_deg % 360.0:.1f}", "T",
              "" if speed_mps is None else f"{speed_mps / KNOT_MPS:.1f}",
              "" if course_deg is None else f"{course_deg % 360.0:.1f}", "T", "", "", "N", name, status, "",
              _hhmmss(utc_s), "A")
    return str(pynmea2.TTM(talker, "TTM", fields))


def encode_tll(target: int, lat_deg: float, lon_deg: float, utc_s: float | None = None, status: str = "T",
               name: str = "", talker: str = "RA") -> str:
    fields = (f"{target:02d}", _dm(lat_deg, 2), "N" if lat_deg >= 0 else "S", _dm(lon_deg, 3),
              "E" if lon_deg >= 0 else "W", name, _hhmmss(utc_s), status, "")
    return str(pynmea2.TLL(talker, "TLL", fields))


def encode_rmc(lat_deg: float, lon_deg: float, sog_mps: float, cog_deg: float, utc_s: float,
               date_ddmmyy: str = "251226", talker: str = "GP") -> str:
    fields = (_hhmmss(utc_s), "A", _dm(lat_deg, 2), "N" if lat_deg >= 0 else "S", _dm(lon_deg, 3),
              "E" if lon_deg >= 0 else "W", f"{sog_mps / KNOT_MPS:.1f}", f"{cog_deg % 360.0:.1f}", date_ddmmyy, "", "",
              "A")
    return str(pynmea2.RMC(talker, "RMC", fields))
