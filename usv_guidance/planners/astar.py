"""Shortest paths on the occupancy grid: A* (the global planner of Step 3) and the
distance-to-goal field that LSDA-APF's default escape descends.

Moves are 8-connected; a diagonal move needs both side cells free (no corner
cutting), the same rule the grid's segment test applies. Costs are in cells.
"""

from __future__ import annotations

import heapq
import math

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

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


def distance_field_cells(grid: OccupancyGrid, goal_cell: tuple[int, int]) -> np.ndarray:
    """Shortest 8-connected path length (cells) from every cell to ``goal_cell``; ``inf`` where unreachable."""
    occ = grid.occupied
    w, h = occ.shape
    idx = np.arange(w * h).reshape(w, h)
    rows, cols, vals = [], [], []
    for dx, dy, cost in _MOVES:
        xs = slice(max(0, -dx), w - max(0, dx))
        ys = slice(max(0, -dy), h - max(0, dy))
        xd = slice(max(0, dx), w - max(0, -dx))
        yd = slice(max(0, dy), h - max(0, -dy))
        ok = ~occ[xs, ys] & ~occ[xd, yd]
        if dx and dy:
            ok &= ~occ[xd, ys] & ~occ[xs, yd]
        rows.append(idx[xs, ys][ok])
        cols.append(idx[xd, yd][ok])
        vals.append(np.full(int(ok.sum()), cost))
    graph = coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(w * h, w * h)).tocsr()
    gx, gy = goal_cell
    if not grid.in_bounds_cell(gx, gy) or occ[gx, gy]:
        return np.full((w, h), np.inf)
    # the graph is symmetric, so distances from the goal are distances to it
    dist = dijkstra(graph, directed=True, indices=int(idx[gx, gy]))
    return dist.reshape(w, h)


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
