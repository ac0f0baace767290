"""The SITL's geofence: the fence items a ground station uploads (mission type 1), as
ArduPilot's AC_PolyFence_loader reads them, and the breach test.

* MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION (5001) / _EXCLUSION (5002): one item per vertex,
  param1 = the polygon's vertex count, consecutive items;
* MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION (5003) / _EXCLUSION (5004): param1 = the radius in m;
* MAV_CMD_NAV_FENCE_RETURN_POINT (5000): stored, not used (Rover's RTL goes home).

The boat is breached when it is outside any inclusion fence or inside any exclusion fence.
A polygon whose vertex count does not match its items is refused at upload, as ArduPilot
refuses it (MAV_MISSION_INVALID).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

from matplotlib.path import Path   # point-in-polygon, as the grid marks fences

from usv_guidance.geo import LocalFrame

VERTEX_INCLUSION, VERTEX_EXCLUSION = 5001, 5002
CIRCLE_INCLUSION, CIRCLE_EXCLUSION = 5003, 5004
RETURN_POINT = 5000


class FenceError(ValueError):
    """The uploaded fence items do not make fences."""


@dataclass(frozen=True)
class Geofence:
    inclusion_polygons: tuple[tuple[tuple[float, float], ...], ...] = ()   # local east/north, m
    exclusion_polygons: tuple[tuple[tuple[float, float], ...], ...] = ()
    inclusion_circles: tuple[tuple[float, float, float], ...] = ()          # east, north, radius (m)
    exclusion_circles: tuple[tuple[float, float, float], ...] = ()

    @property
    def empty(self) -> bool:
        return not (self.inclusion_polygons or self.exclusion_polygons or self.inclusion_circles
                    or self.exclusion_circles)

    @classmethod
    def from_items(cls, items, frame: LocalFrame) -> "Geofence":
        """Fences from stored items (``command``, ``param1``, ``x``/``y`` in degE7, in order)."""
        polys: dict[int, list] = {VERTEX_INCLUSION: [], VERTEX_EXCLUSION: []}
        circles: dict[int, list] = {CIRCLE_INCLUSION: [], CIRCLE_EXCLUSION: []}
        k = 0
        while k < len(items):
            it = items[k]
            if it.command in polys:
                count = int(it.param1)
                run = items[k:k + count]
                if count < 3 or len(run) < count or any(x.command != it.command or int(x.param1) != count for x in run):
                    raise FenceError(f"fence item {k}: a polygon of {count} vertices needs {count} such items")
                polys[it.command].append(tuple(frame.geodetic2enu(x.x / 1e7, x.y / 1e7) for x in run))
                k += count
                continue
            if it.command in circles:
                if not (math.isfinite(it.param1) and it.param1 > 0):
                    raise FenceError(f"fence item {k}: a circle needs a positive radius, got {it.param1}")
                e, n = frame.geodetic2enu(it.x / 1e7, it.y / 1e7)
                circles[it.command].append((e, n, float(it.param1)))
            elif it.command != RETURN_POINT:
                raise FenceError(f"fence item {k}: command {it.command} is no fence item")
            k += 1
        return cls(tuple(polys[VERTEX_INCLUSION]), tuple(polys[VERTEX_EXCLUSION]),
                   tuple(circles[CIRCLE_INCLUSION]), tuple(circles[CIRCLE_EXCLUSION]))

    @cached_property
    def _paths(self) -> tuple[tuple[Path, ...], tuple[Path, ...]]:
        return (tuple(Path(p) for p in self.inclusion_polygons), tuple(Path(p) for p in self.exclusion_polygons))

    def breached(self, east_m: float, north_m: float) -> bool:
        inclusion, exclusion = self._paths
        if any(not p.contains_point((east_m, north_m)) for p in inclusion):
            return True
        if any(p.contains_point((east_m, north_m)) for p in exclusion):
            return True
        if any(math.hypot(east_m - e, north_m - n) > r for e, n, r in self.inclusion_circles):
            return True
        return any(math.hypot(east_m - e, north_m - n) < r for e, n, r in self.exclusion_circles)
