"""The global path (the paper's Step 3): A* between consecutive route points on the
inflated chart, simplified by line of sight to few legs. LSDA-APF then sails those
legs as sub-goals and handles by Eq. (14) what the chart did not know.

A route point inside an exclusion zone (or within its margin), or one that
cannot be reached from the previous one, is an error that names the point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from usv_guidance.mission.chart import Chart
from usv_guidance.mission.model import MissionError
from usv_guidance.planners.astar import astar_path, polyline_from_cells, simplify_line_of_sight
from usv_guidance.sim.metrics import path_length_m


@dataclass(frozen=True)
class GlobalPath:
    points_m: tuple[tuple[float, float], ...]        # sub-goals, route points included, in order
    route_index: tuple[int, ...]                     # for each point, the route point it leads to
    legs_m: tuple[tuple[tuple[float, float], ...], ...]  # the full A* polyline of each leg

    @property
    def length_m(self) -> float:
        return sum(path_length_m(leg) for leg in self.legs_m)


def plan_global_path(chart: Chart, start_m: tuple[float, float] | None = None) -> GlobalPath:
    grid, raw = chart.grid, chart.raw
    src = chart.source
    charted = " or on land, shoal water or a hazard of the chart" if chart.store is not None else ""
    for k, (p, rp) in enumerate(zip(chart.route_m, chart.route)):
        if bool(raw.is_occupied(*p)):
            raise MissionError(f"lies inside an exclusion zone (or outside the inclusion fence){charted}", source=src,
                               field=rp.label)
        if bool(grid.is_occupied(*p)):
            # how far it is, and a margin that keeps it: one cell less, as the margin is laid in cells
            away_m = float(raw.obstacle_distance_m(*p))
            fits_m = math.floor(10.0 * max(away_m - raw.cell_size_m, 0.0)) / 10.0
            hint = f"give a margin of {fits_m:g} m or less" if fits_m > 0 else "it is too close for any margin"
            raise MissionError(f"lies {away_m:.1f} m from a fence, within the {chart.margin_m:g} m margin kept from "
                               f"fences; move it, or {hint}", source=src, field=rp.label)
    start = start_m if start_m is not None else chart.home_m
    if bool(grid.is_occupied(*start)):
        raise MissionError(f"the start ({start[0]:.0f}, {start[1]:.0f}) m lies inside a fence or its margin",
                           source=src, field="home")
    path, k = global_route(grid, start, chart.route_m)
    if path is None:
        raise MissionError(f"cannot be reached from the previous point without crossing a fence{charted}",
                           source=src, field=chart.route[k].label)
    return path


def global_route(grid, start_m, route_m, keep_off_m: float = 0.0) -> tuple[GlobalPath | None, int]:
    """(the global path from ``start_m`` through ``route_m`` on ``grid``, -1), or (None, k) when
    route point k cannot be reached from the one before it: A* from point to point, each leg
    simplified by line of sight.

    Line of sight puts the path's corners on the edge of the rocks' margin, and a vessel cuts a
    corner by up to her turning radius: with ``keep_off_m`` (her turning radius) the path is
    planned that much further off the rocks (the route's own points and cells excepted), and on
    ``grid`` itself where that closes the way."""
    if keep_off_m > 0:
        from usv_guidance.grid import OccupancyGrid, inflate_cells

        wide = OccupancyGrid.from_array(inflate_cells(grid.occupied, keep_off_m, grid.cell_size_m), grid.cell_size_m,
                                        grid.origin_m)
        for p in [start_m, *route_m]:
            ix, iy = wide.world2cell(*p)
            if wide.in_bounds_cell(ix, iy):
                wide.occupied[ix, iy] = grid.occupied[ix, iy]
        path, k = global_route(wide, start_m, route_m)
        if path is not None:
            return path, k
    points: list[tuple[float, float]] = []
    index: list[int] = []
    legs = []
    prev = start_m
    for k, p in enumerate(route_m):
        cells = astar_path(grid, grid.world2cell(*prev), grid.world2cell(*p))
        if cells is None:
            return None, k
        full = polyline_from_cells(grid, cells, prev, p)
        legs.append(tuple(map(tuple, full)))
        simple = simplify_line_of_sight(grid, full)
        for q in simple[1:]:
            points.append((float(q[0]), float(q[1])))
            index.append(k)
        prev = p
    return GlobalPath(tuple(points), tuple(index), tuple(legs)), -1
