"""The A* reference path of Table 3: shortest 8-connected grid path, start to goal."""

from __future__ import annotations

from usv_guidance.grid import OccupancyGrid
from usv_guidance.planners.astar import astar_path, polyline_from_cells
from usv_guidance.sim.metrics import inflection_points, path_length_m


def astar_reference(grid: OccupancyGrid, start_m, goal_m) -> dict | None:
    """A* polyline (start, cell centres, goal) with its length and inflection points; None if unreachable."""
    cells = astar_path(grid, grid.world2cell(*start_m), grid.world2cell(*goal_m))
    if cells is None:
        return None
    pts = polyline_from_cells(grid, cells, start_m, goal_m)
    return {"path_length_m": path_length_m(pts), "inflection_points": inflection_points(pts),
            "path_m": [[float(x), float(y)] for x, y in pts]}
