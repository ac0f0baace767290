"""Shortest paths on the occupancy grid: A* (the global planner of Step 3). The
distance-to-goal field that LSDA-APF's default escape descends is ``distance_field``.

Moves are 8-connected; a diagonal move needs both side cells free (no corner
cutting), the same rule the grid's segment test applies. Costs are in cells.
"""

from __future__ import annotations

import heapq
import math

import numpy as np

from usv_guidance.grid import OccupancyGrid

_SQRT2 = math.sqrt(2.0)
_MOVES = ((1, 0, 1.0), (-1, 0, 1.0), (0, 1, 1.0), (0, -1, 1.0),
          (1, 1, _SQRT2), (1, -1, _SQRT2), (-1, 1, _SQRT2), (-1, -1, _SQRT2))


def _move_allowed(occ: np.ndarray, ix: int, iy: int, dx: int, dy: int) -> bool:
    w, h = occ.shape
    nx, ny = ix + dx, iy + dy
    if not (0 <= nx < w and 0 <= ny < h) or occ[nx, ny]:
        return False
    return not (dx and dy and (occ[ix + dx, iy] or occ[ix, iy + dy]))


def astar_path(grid: OccupancyGrid, start_cell: tuple[int, int], goal_cell: tuple[int, int]) -> list[tuple[int, int]] | None:
    """Cells from start to goal (both included), or ``None`` when the goal cannot be reached."""
    occ = grid.occupied
    for name, (x, y) in (("start", start_cell), ("goal", goal_cell)):
        if not grid.in_bounds_cell(x, y) or occ[x, y]:
            return None
    gx, gy = goal_cell

    def h(x: int, y: int) -> float:  # octile distance, admissible and consistent
        dx, dy = abs(x - gx), abs(y - gy)
        return (dx + dy) + (_SQRT2 - 2.0) * min(dx, dy)

    g_cost = {start_cell: 0.0}
    parent: dict[tuple[int, int], tuple[int, int]] = {}
    heap = [(h(*start_cell), 0.0, start_cell)]
    closed = set()
    while heap:
        _, g, cell = heapq.heappop(heap)
        if cell in closed:
            continue
        if cell == goal_cell:
            path = [cell]
            while cell in parent:
                cell = parent[cell]
                path.append(cell)
            return path[::-1]
        closed.add(cell)
        x, y = cell
        for dx, dy, cost in _MOVES:
            if not _move_allowed(occ, x, y, dx, dy):
                continue
            nxt = (x + dx, y + dy)
            ng = g + cost
            if ng < g_cost.get(nxt, math.inf):
                g_cost[nxt] = ng
                parent[nxt] = cell
                heapq.heappush(heap, (ng + h(*nxt), ng, nxt))
    return None


def polyline_from_cells(grid: OccupancyGrid, cells, start_m=None, goal_m=None) -> np.ndarray:
    """World polyline through the cells' centres, starting and ending at the exact points when given."""
    e, n = grid.cell2world(np.array([c[0] for c in cells]), np.array([c[1] for c in cells]))
    pts = np.column_stack([e, n])
    if start_m is not None:
        pts[0] = start_m
    if goal_m is not None:
        pts[-1] = goal_m
    return pts


def simplify_line_of_sight(grid: OccupancyGrid, points: np.ndarray) -> np.ndarray:
    """Drop every vertex that the previous kept vertex can see past (string pulling)."""
    if len(points) <= 2:
        return np.asarray(points, dtype=float)
    kept = [points[0]]
    i = 0
    while i < len(points) - 1:
        j = len(points) - 1
        while j > i + 1 and not grid.segment_free(points[i], points[j]):
            j -= 1
        kept.append(points[j])
        i = j
    return np.asarray(kept, dtype=float)
