"""Fence and rally items as ArduPilot stores them, read into ``Fences`` and rally points: one
reading for a ``QGC WPL 110`` file's fence rows and for the fence and rally an autopilot
serves (MAVLink mission types 1 and 2).

* 5001 / 5002 (polygon vertex, inclusion / exclusion): one item per vertex, in order,
  param1 = the polygon's vertex count (at least 3), the vertices next to each other;
* 5003 / 5004 (circle, inclusion / exclusion): param1 = the radius in metres;
* 5000 (the fence's return point) is read and left: a boat's return is the mission's;
* 5100 (rally point).
"""

from __future__ import annotations

from usv_guidance.limits import MAX_DISTANCE_M
from usv_guidance.mission import commands as C
from usv_guidance.mission.model import Circle, Fences, MissionError

FENCE_RETURN_POINT = 5000
POLYGON_VERTICES = (C.FENCE_POLYGON_VERTEX_INCLUSION, C.FENCE_POLYGON_VERTEX_EXCLUSION)
CIRCLES = (C.FENCE_CIRCLE_INCLUSION, C.FENCE_CIRCLE_EXCLUSION)
FENCE_COMMANDS = POLYGON_VERTICES + CIRCLES + (FENCE_RETURN_POINT,)


def fences_from_rows(rows, source: str) -> tuple[Fences, list[tuple[float, float, float]]]:
    """(fences, rally points) from fence and rally rows ``(where, index, command, param1, lat,
    lon, alt)`` in order; ``where`` names the row in an error ("line 7", "fence item 3"),
    ``index`` is its place among all rows (a polygon's vertices must be consecutive)."""
    incl_p, excl_p, incl_c, excl_c, rally = [], [], [], [], []
    pending: list[tuple[float, float]] = []
    kind = count = last = None
    for where, index, command, p1, lat, lon, alt in rows:
        if pending and (command != kind or index != last + 1):
            raise MissionError("fence polygon ends before all its vertices", source=source, field=where)
        last = index
        if command in POLYGON_VERTICES:
            if not pending:
                kind, count = command, int(p1)
                if count < 3:
                    raise MissionError(f"a fence polygon needs at least 3 vertices, param1 says {count}",
                                       source=source, field=where)
            pending.append((lat, lon))
            if len(pending) == count:
                (incl_p if command == C.FENCE_POLYGON_VERTEX_INCLUSION else excl_p).append(tuple(pending))
                pending = []
        elif command in CIRCLES:
            if not 0 < p1 <= MAX_DISTANCE_M:
                raise MissionError(f"fence circle radius (param1) must be positive and at most {MAX_DISTANCE_M:g} m, "
                                   f"not {p1:g}", source=source, field=where)
            (incl_c if command == C.FENCE_CIRCLE_INCLUSION else excl_c).append(Circle(lat, lon, p1))
        elif command == C.RALLY_POINT:
            rally.append((lat, lon, alt))
        elif command != FENCE_RETURN_POINT:
            raise MissionError(f"command {command} is no fence or rally item", source=source, field=where)
    if pending:
        raise MissionError("fence polygon ends before all its vertices", source=source, field=rows[-1][0])
    return Fences(tuple(incl_p), tuple(excl_p), tuple(incl_c), tuple(excl_c)), rally
