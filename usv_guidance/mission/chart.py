"""The chart the planner sees: a mission's fences on an occupancy grid in its local frame.

* The local frame is an azimuthal equidistant projection centred on home (or the
  first waypoint): distances and bearings from home are exact and the scale error
  within a few kilometres is below 1e-6 (``geo.LocalFrame``).
* Exclusion polygons and circles become occupied cells; with an inclusion polygon
  (or circle), everything outside it is occupied too.
* Then every occupied cell is inflated by ``margin_m`` (default: the safe
  distance), so the boat keeps that much water from every fence.
* With a nautical chart (``enc``: the features ``charts.rules`` keeps for her draft), the
  chart's cells that are no water for her (land, shallow, hazards, uncharted) are occupied
  too, inflated by ``chart_margin_m`` (default ``charts.rules.default_margin_m``: her
  turning radius at ``default_speed_mps`` and ``turn_rate_deg_s``, at least a cell). The
  fences keep their own margin.
* The grid covers home, every route point and every fence plus ``border_m`` of
  open water; unless given, the cell size follows the mission's scale: its
  extent / 250, no coarser than half the fence margin, within [1, 25] m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from matplotlib.path import Path as MplPath

from usv_guidance.geo import LocalFrame
from usv_guidance.grid import OccupancyGrid, inflate_cells
from usv_guidance.kinematics import SMALL_BOAT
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
    store: object | None = None        # charts.store.ChartStore in this frame, when a chart was given
    chart_margin_m: float = 0.0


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


class _FencesM:
    """A mission's fences in the local frame: exclusion and inclusion polygons and circles."""

    def __init__(self, frame: LocalFrame, f) -> None:
        self.polys = {kind: [[frame.geodetic2enu(lat, lon) for lat, lon in poly] for poly in group]
                      for kind, group in (("in", f.inclusion_polygons), ("out", f.exclusion_polygons))}
        self.circles = {kind: [(*frame.geodetic2enu(c.lat_deg, c.lon_deg), c.radius_m) for c in group]
                        for kind, group in (("in", f.inclusion_circles), ("out", f.exclusion_circles))}

    @property
    def corners(self) -> list[tuple[float, float]]:
        """Every point the grid must hold: the polygons' vertices and the circles' boxes."""
        pts = [p for group in self.polys.values() for poly in group for p in poly]
        for group in self.circles.values():
            for e, n, r in group:
                pts.extend([(e - r, n - r), (e + r, n + r)])
        return pts

    def mark(self, raw: OccupancyGrid) -> OccupancyGrid:
        """The fences on ``raw``: exclusion zones occupied; with an inclusion zone, every cell
        whose centre lies in none of them occupied too."""
        w, h, cell = raw.width, raw.height, raw.cell_size_m
        for poly in self.polys["out"]:
            raw.mark_polygon(poly)
        for e, n, r in self.circles["out"]:
            raw.mark_circle((e, n), r)
        if self.polys["in"] or self.circles["in"]:
            # cells whose centre lies inside an inclusion zone are water; the rest is not
            ce, cn = raw.cell2world(*np.meshgrid(np.arange(w), np.arange(h), indexing="ij"))
            centre_inside = np.zeros((w, h), dtype=bool)
            for poly in self.polys["in"]:
                centre_inside |= MplPath(np.asarray(poly)).contains_points(
                    np.column_stack([ce.ravel(), cn.ravel()])).reshape(w, h)
            for e, n, r in self.circles["in"]:
                centre_inside |= np.hypot(ce - e, cn - n) <= r
            raw = OccupancyGrid.from_array(raw.occupied | ~centre_inside, cell, raw.origin_m)
        return raw


def choose_cell_size_m(extent_m: float, margin_m: float) -> float:
    """extent / 250 (a few hundred cells across), at most half the margin, within [1, 25] m."""
    return float(min(25.0, max(1.0, min(extent_m / 250.0, margin_m / 2.0 if margin_m > 0 else 25.0))))


def build_chart(m: Mission, *, margin_m: float = 50.0, cell_size_m: float | None = None, border_m: float | None = None,
                default_speed_mps: float = 2.0, extra_points_deg=(), enc=None,
                chart_margin_m: float | None = None,
                turn_rate_deg_s: float = SMALL_BOAT.max_turn_rate_deg_s) -> Chart:
    route, _ = m.route(default_speed_mps)
    frame = LocalFrame(*_origin(m, route))
    pts = [frame.geodetic2enu(p.lat_deg, p.lon_deg) for p in route] + [(0.0, 0.0)]
    pts += [frame.geodetic2enu(lat, lon) for lat, lon in extra_points_deg]
    zones = _FencesM(frame, m.fences)
    pts += zones.corners
    arr = np.array(pts, dtype=float)
    lo, hi = arr.min(axis=0), arr.max(axis=0)
    store = None
    if enc is not None:      # room for the way round what the chart puts between the route's points
        from usv_guidance.charts.store import ChartStore

        store = ChartStore(enc, frame)
        dlo, dhi = detour_box_m(store, [(0.0, 0.0)] + [frame.geodetic2enu(p.lat_deg, p.lon_deg) for p in route])
        lo, hi = np.minimum(lo, dlo), np.maximum(hi, dhi)
    extent = float(max((hi - lo).max(), 1.0))
    cell = cell_size_m or choose_cell_size_m(extent, margin_m)
    chart_margin = margin_m
    if enc is not None:
        from usv_guidance.charts.rules import default_margin_m

        chart_margin = (default_margin_m(default_speed_mps, turn_rate_deg_s, cell) if chart_margin_m is None
                        else chart_margin_m)
    border = border_m if border_m is not None else max(2.0 * margin_m, 0.1 * extent, 10.0 * cell)
    lo, hi = lo - border, hi + border
    w, h = (int(math.ceil(v / cell)) for v in (hi - lo))
    problem = grid_problem(w, h, cell)
    if problem:
        raise MissionError(f"the chart: {problem}", source=m.source)
    raw = zones.mark(OccupancyGrid(w, h, cell, (float(lo[0]), float(lo[1]))))
    route_m = [frame.geodetic2enu(p.lat_deg, p.lon_deg) for p in route]
    return _with_chart(Chart(frame, raw, raw, route, route_m, (0.0, 0.0), margin_m, m.source), enc, chart_margin, store)


def _with_chart(chart: Chart, enc, chart_margin_m: float, store=None) -> Chart:
    """The chart's grid: the fences (``chart.raw``) inflated by the fence margin, and the
    nautical chart's cells that are no water (``enc``, if any; ``store``, its ``ChartStore`` in
    the chart's frame if already made) inflated by ``chart_margin_m``."""
    raw = chart.raw
    cell = raw.cell_size_m
    occ = inflate_cells(raw.occupied, chart.margin_m, cell)
    if enc is not None:
        from usv_guidance.charts.store import ChartStore

        store = store or ChartStore(enc, chart.frame)
        lo = raw.origin_m
        hi = (lo[0] + raw.width * cell, lo[1] + raw.height * cell)
        if not store.covers_m(lo, hi):
            from usv_guidance.charts.enc import ChartError

            raise ChartError("no chart cell covers the mission's waters", source=enc.cells.describe())
        charted = store.rasterise(raw.width, raw.height, cell, lo)
        raw = OccupancyGrid.from_array(raw.occupied | charted, cell, lo)
        occ = occ | inflate_cells(charted, chart_margin_m, cell)
    grid = OccupancyGrid.from_array(occ, cell, raw.origin_m)
    return Chart(chart.frame, grid, raw, chart.route, chart.route_m, chart.home_m, chart.margin_m, chart.source, store,
                 chart_margin_m)


def detour_box_m(store, points_m, coarse_cell_m: float | None = None):
    """(lo, hi) of the box that holds ``points_m`` and a coarse way between each two in turn
    on the chart (A* on the whole chart at ``coarse_cell_m``, default its extent / 400, with
    the optimistic raster: ``ChartStore.rasterise(edges=False)``): a window round the
    straight legs alone leaves out the way round a spit, and the planner cannot find a
    detour its grid does not hold. A leg with no coarse way adds only its ends."""
    from usv_guidance.planners.astar import astar_path

    pts = [tuple(map(float, p)) for p in points_m]
    w, s, e, n = store.bounds_m()
    c = coarse_cell_m or max(50.0, max(e - w, n - s) / 400.0)
    origin = (w - c, s - c)
    width, height = int(math.ceil((e - w) / c)) + 2, int(math.ceil((n - s) / c)) + 2
    coarse = OccupancyGrid.from_array(store.rasterise(width, height, c, origin, edges=False), c, origin)
    every = list(pts)
    for a, b in zip(pts, pts[1:]):
        ca, cb = coarse.world2cell(*a), coarse.world2cell(*b)
        if not (coarse.in_bounds_cell(*ca) and coarse.in_bounds_cell(*cb)):
            continue
        coarse.occupied[ca] = coarse.occupied[cb] = False     # she is there: the ends are water
        cells = astar_path(coarse, ca, cb)
        if cells:
            ix, iy = np.array(cells).T
            every.extend(zip(*coarse.cell2world(ix, iy)))
    arr = np.array(every, dtype=float)
    return arr.min(axis=0), arr.max(axis=0)


def chart_around(frame: LocalFrame, route_m, home_m, *, border_m: float, cell_size_m: float, enc=None,
                 chart_margin_m: float = 0.0, source: str = "", extra_points_m=(), fences=None,
                 fence_margin_m: float = 0.0) -> Chart:
    """The chart of a route known only by its points (a mission downloaded from an autopilot):
    the box round ``route_m``, ``home_m``, ``extra_points_m`` (the boat), the autopilot's
    ``fences`` (``Fences``, inflated by ``fence_margin_m`` as a plan's are) and, with a
    nautical chart ``enc``, the coarse way round what it puts between them
    (``detour_box_m``), plus ``border_m``. Its route points are labelled "waypoint k"."""
    zones = _FencesM(frame, fences) if fences is not None and not fences.empty else None
    pts = np.array(list(route_m) + [tuple(home_m)] + [tuple(p) for p in extra_points_m]
                   + (zones.corners if zones else []), dtype=float)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    store = None
    if enc is not None:      # room for the way round what the chart puts between the waypoints
        from usv_guidance.charts.store import ChartStore

        store = ChartStore(enc, frame)
        dlo, dhi = detour_box_m(store, [tuple(home_m)] + [tuple(p) for p in route_m])
        lo, hi = np.minimum(lo, dlo), np.maximum(hi, dhi)
    lo, hi = lo - border_m, hi + border_m
    w, h = (int(math.ceil(v / cell_size_m)) for v in (hi - lo))
    problem = grid_problem(w, h, cell_size_m)
    if problem:
        raise MissionError(f"the chart: {problem}", source=source)
    raw = OccupancyGrid(w, h, cell_size_m, (float(lo[0]), float(lo[1])))
    if zones:
        raw = zones.mark(raw)
    route = [RoutePoint(*frame.enu2geodetic(*p), speed_mps=1.0, label=f"waypoint {k}")
             for k, p in enumerate(route_m, start=1)]
    chart = Chart(frame, raw, raw, route, [tuple(p) for p in route_m], tuple(home_m), fence_margin_m if zones else 0.0,
                  source)
    return _with_chart(chart, enc, chart_margin_m, store)


def _where(frame: LocalFrame, point_m) -> str:
    lat, lon = frame.enu2geodetic(*point_m)
    return f"{abs(lat):.4f} {'N' if lat >= 0 else 'S'} {abs(lon):.4f} {'E' if lon >= 0 else 'W'}"


def chart_problems(chart: Chart) -> tuple[list[str], list[str]]:
    """(problems, warnings) of the mission against the nautical chart, in the words an operator
    reads: each waypoint that is no water for her and each leg that crosses land, shoal water,
    a hazard or uncharted water (the first thing it meets), e.g. "leg 3 crosses a depth area
    0.0-1.8 m at 38.9712 N 76.4503 W". Leg k runs from waypoint k-1 (home, for the first) to
    waypoint k. What the start of a leg already lies in is not counted again for that leg
    (the waypoint's own line says it); home on or beside a hazard is only a warning: she is
    there, and leaving is the way out."""
    store = chart.store
    if store is None:
        return [], []
    problems, warnings = [], []
    ends = [chart.home_m] + list(chart.route_m)
    classes = store.classify_m([p[0] for p in ends], [p[1] for p in ends])
    article = {"land": "on land", "shallow": "in shallow water", "hazard": "on a hazard",
               "uncharted": "in uncharted water"}
    for k, (p, c) in enumerate(zip(ends, classes)):
        if c.klass == "water":
            continue
        text = f"{article[c.klass]}: {c.detail} at {_where(chart.frame, p)}"
        if k == 0:
            warnings.append(f"home is {text}")
        else:
            label = chart.route[k - 1].label
            problems.append(f"waypoint {k}{'' if label == f'waypoint {k}' else f' ({label})'} lies {text}")
    for k in range(1, len(ends)):
        a, b = ends[k - 1], ends[k]
        start = {c.feature for c in store.crossings(a, a)}
        for cr in store.crossings(a, b):
            if cr.feature in start:
                continue
            klass, detail = store.describe(cr.feature)
            problems.append(f"leg {k} crosses {_a(detail)} at {_where(chart.frame, cr.point_m)}")
            break
    return problems, warnings


def _a(detail: str) -> str:
    """'a depth area 0.0-1.8 m', 'an obstruction, depth unknown', 'land area' -> 'land'."""
    if detail.startswith("land area"):
        return "land" + detail[len("land area"):]
    return ("an " if detail[:1] in "aeiou" else "a ") + detail
