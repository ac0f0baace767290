"""The chart the planner sees: a mission's fences on an occupancy grid in its local frame.

* The local frame is an azimuthal equidistant projection centred on home (or the
  first waypoint): distances and bearings from home are exact and the scale error
  within a few kilometres is below 1e-6 (``geo.LocalFrame``).
* Exclusion polygons and circles become occupied cells; with an inclusion polygon
  (or circle), everything outside it is occupied too.
* Then every occupied cell is inflated by ``margin_m`` (default: the safe
  distance), so the boat keeps that much water from every fence.
* The grid covers home, every route point and every fence plus ``border_m`` of
  open water; unless given, the cell size follows the mission's scale: its
  extent / 250, no coarser than half the margin, within [1, 25] m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from matplotlib.path import Path as MplPath
from scipy import ndimage

from usv_guidance.geo import LocalFrame
from usv_guidance.grid import OccupancyGrid
from usv_guidance.limits import grid_problem
from usv_guidance.mission.model import Mission, MissionError, RoutePoint


@dataclass
class Chart:
    frame: LocalFrame
    grid: OccupancyGrid
    raw: OccupancyGrid          # the fences before inflation
    route: list[RoutePoint]
    route_m: list[tuple[float, float]]
    home_m: tuple[float, float]
    margin_m: float
    source: str = ""


def _origin(m: Mission, route: list[RoutePoint]) -> tuple[float, float]:
    if m.home is not None:
        return m.home[0], m.home[1]
    if route:
        return route[0].lat_deg, route[0].lon_deg
    f = m.fences
    for poly in f.inclusion_polygons + f.exclusion_polygons:
        return poly[0]
    for c in f.inclusion_circles + f.exclusion_circles:
        return c.lat_deg, c.lon_deg
    raise MissionError("has no home, no waypoint and no fence: nothing to chart", source=m.source)


def choose_cell_size_m(extent_m: float, margin_m: float) -> float:
    """extent / 250 (a few hundred cells across), at most half the margin, within [1, 25] m."""
    return float(min(25.0, max(1.0, min(extent_m / 250.0, margin_m / 2.0 if margin_m > 0 else 25.0))))


def build_chart(m: Mission, *, margin_m: float = 50.0, cell_size_m: float | None = None, border_m: float | None = None,
                default_speed_mps: float = 2.0, extra_points_deg=()) -> Chart:
    route, _ = m.route(default_speed_mps)
    frame = LocalFrame(*_origin(m, route))
    pts = [frame.geodetic2enu(p.lat_deg, p.lon_deg) for p in route] + [(0.0, 0.0)]
    pts += [frame.geodetic2enu(lat, lon) for lat, lon in extra_points_deg]
    f = m.fences
    polys_m = {kind: [[frame.geodetic2enu(lat, lon) for lat, lon in poly] for poly in group]
               for kind, group in (("in", f.inclusion_polygons), ("out", f.exclusion_polygons))}
    for group in polys_m.values():
        for poly in group:
            pts.extend(poly)
    circles_m = {kind: [(*frame.geodetic2enu(c.lat_deg, c.lon_deg), c.radius_m) for c in group]
                 for kind, group in (("in", f.inclusion_circles), ("out", f.exclusion_circles))}
    for group in circles_m.values():
        for e, n, r in group:
            pts.extend([(e - r, n - r), (e + r, n + r)])
    arr = np.array(pts, dtype=float)
    lo, hi = arr.min(axis=0), arr.max(axis=0)
    extent = float(max((hi - lo).max(), 1.0))
    cell = cell_size_m or choose_cell_size_m(extent, margin_m)
    border = border_m if border_m is not None else max(2.0 * margin_m, 0.1 * extent, 10.0 * cell)
    lo, hi = lo - border, hi + border
    w, h = (int(math.ceil(v / cell)) for v in (hi - lo))
    problem = grid_problem(w, h, cell)
    if problem:
        raise MissionError(f"the chart: {problem}", source=m.source)
    raw = OccupancyGrid(w, h, cell, (float(lo[0]), float(lo[1])))
    for poly in polys_m["out"]:
        raw.mark_polygon(poly)
    for e, n, r in circles_m["out"]:
        raw.mark_circle((e, n), r)
    if polys_m["in"] or circles_m["in"]:
        # cells whose centre lies inside an inclusion zone are water; the rest is not
        ce, cn = raw.cell2world(*np.meshgrid(np.arange(w), np.arange(h), indexing="ij"))
        centre_inside = np.zeros((w, h), dtype=bool)
        for poly in polys_m["in"]:
            centre_inside |= MplPath(np.asarray(poly)).contains_points(
                np.column_stack([ce.ravel(), cn.ravel()])).reshape(w, h)
        for e, n, r in circles_m["in"]:
            centre_inside |= np.hypot(ce - e, cn - n) <= r
        raw = OccupancyGrid.from_array(raw.occupied | ~centre_inside, cell, raw.origin_m)
    occ = raw.occupied
    if margin_m > 0 and occ.any():
        dist_cells = ndimage.distance_transform_edt(~occ)
        occ = occ | (dist_cells * cell <= margin_m + 0.5 * cell)
    grid = OccupancyGrid.from_array(occ, cell, raw.origin_m)
    route_m = [frame.geodetic2enu(p.lat_deg, p.lon_deg) for p in route]
    return Chart(frame, grid, raw, route, route_m, (0.0, 0.0), margin_m, m.source)
