"""AIS from NMEA 0183 (``!AIVDM`` / ``!AIVDO``): sentences in, vessel reports out (pyais).

``AisDecoder.feed(line)`` takes one line as a receiver sends it and returns the
reports it completes. It accepts NMEA 4.0 tag blocks (``\\s:...*hh\\!AIVDM...``),
receiver metadata after the checksum (``...,0*7A,d-109,S2105,...``) and any
talker (``!AIVDM``, ``!BSVDM``, ``!SAVDM``...). It reassembles multi-sentence
messages (types 5 and 24 come in two), and it drops -- and counts, by reason in
``dropped`` -- comments and junk, other NMEA sentences, bad or missing checksums,
orphan fragments, empty payloads, message types that carry no vessel position or
static data, and ``!AIVDO`` (the own ship: never a target).

Used: types 1, 2, 3 (class A position), 18 (class B position), 19 (class B
extended: position and static), 27 (long-range position), 5 (class A static:
name, dimensions, ship type) and 24 parts A (name) and B (dimensions, type).
"Not available" values become None: lat 91, lon 181 (no position: a report
without one updates nothing but the static data), SOG 102.3 kn, COG 360,
heading 511. Speeds are converted from knots to m/s.
"""

from __future__ import annotations

import enum
import math
from collections import Counter, OrderedDict
from dataclasses import dataclass

from pyais.exceptions import AISBaseException
from pyais.messages import NMEAMessage, NMEASentenceFactory

from usv_guidance.units import KNOT_MPS

POSITION_TYPES = {1, 2, 3, 18, 19, 27}
STATIC_TYPES = {5, 19, 24}
MAX_PENDING_GROUPS = 64


@dataclass(frozen=True)
class AisPosition:
    mmsi: int
    lat_deg: float
    lon_deg: float
    cog_deg: float | None
    sog_mps: float | None
    heading_deg: float | None
    msg_type: int
    rot_deg_s: float | None = None     # rate of turn (+ = to starboard), when the report gives one


# ITU-R M.1371 (message 5, 19, 24B): the reference point's distances to bow and stern are
# 0-511 m and to port and starboard 0-63 m, so no AIS hull is longer or wider than these
MAX_LENGTH_M = 511.0 + 511.0
MAX_BEAM_M = 63.0 + 63.0


@dataclass(frozen=True)
class AisStatic:
    mmsi: int
    name: str | None
    length_m: float | None
    beam_m: float | None
    ship_type: int | None
    msg_type: int

    @property
    def plausible_size(self) -> bool:
        """The hull fits in what AIS can say (``MAX_LENGTH_M``, ``MAX_BEAM_M``): a MAVLink
        AIS_VESSEL carries 16-bit distances, and one once made a hull of 131 km."""
        return (self.length_m or 0.0) <= MAX_LENGTH_M and (self.beam_m or 0.0) <= MAX_BEAM_M


def _strip_metadata(line: str) -> str:
    """Cut receiver metadata after the checksum: ``...,0*7A,d-109,...`` -> ``...,0*7A``."""
    bang = max(line.rfind("!"), 0)
    star = line.find("*", bang)
    if star != -1 and len(line) > star + 3 and line[star + 3] == ",":
        return line[: star + 3]
    return line


def _float_or_none(v) -> float | None:
    if v is None:
        return None
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if math.isfinite(f) else None


def _position(msg, t: int) -> AisPosition | None:
    lat, lon = _float_or_none(getattr(msg, "lat", None)), _float_or_none(getattr(msg, "lon", None))
    if lat is None or lon is None or abs(lat) >= 91.0 or abs(lon) >= 181.0 or abs(lat) > 90 or abs(lon) > 180:
        return None
    sog = _float_or_none(getattr(msg, "speed", None))
    if sog is not None and (sog >= 102.2 or (t == 27 and sog >= 63)):
        sog = None
    cog = _float_or_none(getattr(msg, "course", None))
    if cog is not None and (cog >= 360.0 or (t == 27 and cog >= 511)):
        cog = None
    heading = _float_or_none(getattr(msg, "heading", None))
    if heading is not None and heading >= 360.0:
        heading = None
    return AisPosition(int(msg.mmsi), lat, lon, cog, None if sog is None else sog * KNOT_MPS, heading, t, _rot(msg))


def _rot(msg) -> float | None:
    """A Class A report's rate of turn in deg/s: pyais gives deg/min (ITU-R M.1371's
    ROT_AIS = 4.733 sqrt(ROT), decoded); +-127 (turning, no turn indicator: the sign only) and
    -128 (none) are no rate."""
    turn = getattr(msg, "turn", None)
    if isinstance(turn, enum.Enum) or not isinstance(turn, (int, float)) or not math.isfinite(turn) or abs(turn) >= 127:
        return None
    return float(turn) / 60.0


def _static(msg, t: int) -> AisStatic | None:
    name = getattr(msg, "shipname", None)
    name = name.strip().strip("@").strip() if isinstance(name, str) else None
    dims = [getattr(msg, k, None) for k in ("to_bow", "to_stern", "to_port", "to_starboard")]
    length = beam = None
    if all(isinstance(d, int) for d in dims):
        length = float(dims[0] + dims[1]) or None
        beam = float(dims[2] + dims[3]) or None
    ship_type = getattr(msg, "ship_type", None)
    ship_type = int(ship_type) if ship_type is not None else None
    if name is None and length is None and beam is None and ship_type is None:
        return None
    return AisStatic(int(msg.mmsi), name or None, length, beam, ship_type or None, t)


class AisDecoder:
    def __init__(self) -> None:
        self.dropped: Counter = Counter()
        self.counts: Counter = Counter()      # decoded messages by kind: position, static, by type
        self._pending: OrderedDict = OrderedDict()

    def feed(self, line: str | bytes) -> list:
        if isinstance(line, bytes):
            line = line.decode("ascii", "replace")
        line = line.strip()
        if not line:
            return []
        if line.startswith("#"):
            self.dropped["comment"] += 1
            return []
        start = line.find("!")
        if start == -1:
            self.dropped["not-ais" if line.startswith("$") else "junk"] += 1
            return []
        if start > 0 and not line.startswith("\\"):
            line = line[start:]
        line = _strip_metadata(line)
        body = line[line.find("!"):]
        if "*" not in body:
            self.dropped["no-checksum"] += 1
            return []
        try:
            sentence = NMEASentenceFactory.produce(line.encode("ascii", "replace"))
        except AISBaseException:
            self.dropped["junk"] += 1
            return []
        except Exception:  # pyais raises plain errors on some malformed fields
            self.dropped["junk"] += 1
            return []
        if not sentence.is_valid:
            self.dropped["bad-checksum"] += 1
            return []
        if sentence.type == "VDO":
            self.dropped["own-ship"] += 1
            return []
        if not sentence.payload:
            self.dropped["empty-payload"] += 1
            return []
        if sentence.frag_cnt == 1:
            return self._decode(sentence)
        return self._fragment(sentence)

    def _fragment(self, s) -> list:
        key = (s.talker_id, s.channel, s.seq_id, s.frag_cnt)
        group = self._pending.get(key)
        if s.frag_num == 1:
            if group:
                self.dropped["orphan-fragment"] += len(group)
            self._pending[key] = group = {1: s}
            self._pending.move_to_end(key)
            while len(self._pending) > MAX_PENDING_GROUPS:
                _, old = self._pending.popitem(last=False)
                self.dropped["orphan-fragment"] += len(old)
            return []
        if group is None or (s.frag_num - 1) not in group or s.frag_num > s.frag_cnt:
            self.dropped["orphan-fragment"] += 1
            return []
        group[s.frag_num] = s
        if len(group) < s.frag_cnt:
            return []
        del self._pending[key]
        whole = NMEAMessage.assemble_from_iterable([group[k] for k in range(1, s.frag_cnt + 1)])
        return self._decode(whole)

    def _decode(self, sentence) -> list:
        try:
            msg = sentence.decode()
        except AISBaseException:
            self.dropped["undecodable"] += 1
            return []
        except Exception:
            self.dropped["undecodable"] += 1
            return []
        t = int(msg.msg_type)
        out: list = []
        if t in POSITION_TYPES:
            pos = _position(msg, t)
            if pos is not None:
                out.append(pos)
                self.counts["position"] += 1
            elif t not in STATIC_TYPES:
                self.counts["position-not-available"] += 1
        if t in STATIC_TYPES:
            st = _static(msg, t)
            if st is not None:
                out.append(st)
                self.counts["static"] += 1
        if t not in POSITION_TYPES | STATIC_TYPES:
            self.dropped[f"type-{t}"] += 1
        self.counts[f"type-{t}"] += 1
        return out

    def flush(self) -> None:
        """Count the fragments still waiting for their partners (end of a file)."""
        for group in self._pending.values():
            self.dropped["orphan-fragment"] += len(group)
        self._pending.clear()
