"""``QGC WPL 110`` text files (QGroundControl and Mission Planner waypoint files): reader.

One item per line, tab separated (any whitespace is accepted):
``seq current frame command p1 p2 p3 p4 lat lon alt autocontinue``; CRLF or LF,
with or without a final newline. Row 0 is home when it is a NAV_WAYPOINT (as
QGroundControl and ArduPilot write it); otherwise (a TAKEOFF, say) the file has
no home row and row 0 is the first item. Fence rows as ArduPilot writes them
(5001/5002 polygon vertices, param1 = the polygon's vertex count; 5003/5004
circles, param1 = radius) become fences, rally rows (5100) rally points.

Written by hand rather than with pymavlink's ``mavwp`` loader: the core does not
import pymavlink, and every error here names the line and the field.
"""

from __future__ import annotations

import math
from pathlib import Path

from usv_guidance.mission import commands as C
from usv_guidance.mission.fence_items import FENCE_COMMANDS, fences_from_rows
from usv_guidance.mission.model import read_mission_text, skipped_command_warnings, Fences, Item, Mission, MissionError

HEADER = "QGC WPL 110"
FIELDS = ("seq", "current", "frame", "command", "param1", "param2", "param3", "param4", "latitude", "longitude",
          "altitude", "autocontinue")


def parse_wpl(text: str, source: str) -> Mission:
    lines = text.splitlines()
    if not lines or not text.strip():
        raise MissionError("the file is empty", source=source)
    first = lines[0].strip()
    if first.startswith("RALLY"):
        raise MissionError("a MAVProxy rally file (RALLY lines), not a QGC WPL mission", source=source, field="line 1")
    if first != HEADER:
        raise MissionError(f"not a waypoint file: line 1 must be {HEADER!r}, not {first[:40]!r}", source=source,
                           field="line 1")
    rows = []
    for n, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        parts = line.split()
        if len(parts) != 12:
            raise MissionError(f"needs 12 fields, has {len(parts)}", source=source, field=f"line {n}")
        vals = []
        for name, p in zip(FIELDS, parts):
            try:
                v = float(p)
            except ValueError:
                raise MissionError(f"{name} {p!r} is not a number", source=source, field=f"line {n}") from None
            if not math.isfinite(v):
                raise MissionError(f"{name} must be finite, not {p}", source=source, field=f"line {n}")
            vals.append(v)
        rows.append((n, vals))
    if not rows:
        raise MissionError("no mission items", source=source, field="line 2")
    home = None
    warnings: list[str] = []
    items: list[Item] = []
    fence_rows = []
    for idx, (n, v) in enumerate(rows):
        seq, current, frame, command, p1, p2, p3, p4, lat, lon, alt, auto = v
        command = int(command)
        if command in C.NAV_WITH_POSITION or command in FENCE_COMMANDS or command == C.RALLY_POINT:
            if not (-90 <= lat <= 90 and -180 <= lon <= 180):
                raise MissionError(f"latitude/longitude {lat}, {lon} out of range", source=source, field=f"line {n}")
        if idx == 0 and command == C.NAV_WAYPOINT:
            home = None if lat == 0 and lon == 0 else (lat, lon, alt)
            continue
        if command in FENCE_COMMANDS or command == C.RALLY_POINT:
            fence_rows.append((f"line {n}", idx, command, p1, lat, lon, alt))
            continue
        items.append(Item(command, int(frame), (p1, p2, p3, p4), lat, lon, alt, bool(auto), len(items) + 1))
    fences, rally = fences_from_rows(fence_rows, source) if fence_rows else (Fences(), [])
    warnings.extend(skipped_command_warnings(items))
    return Mission(source, home, items, None, fences, rally, warnings)


def load_wpl(path: str | Path) -> Mission:
    return parse_wpl(read_mission_text(path), str(path))
