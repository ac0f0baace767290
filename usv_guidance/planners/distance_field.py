"""The distance-to-goal field over the occupancy grid: a compiled Dijkstra.

Moves are 8-connected, 1 cell straight and sqrt(2) diagonal; a move needs both cells
free, and a diagonal both side cells too (no corner cutting: the grid's segment test
applies the same rule). The result is the shortest path length in cells from every cell
to the goal cell, ``inf`` where the goal cannot be reached.

Why compiled: scipy's ``csgraph.dijkstra`` needs the grid as a sparse graph first. On a
2000 x 2000 chart (10 km at 5 m cells) that is 32 million edges: 2.1 s and 1.7 GB, almost
all of it the graph. This walks the grid itself.

Why no heap: every move costs at least 1 cell, so the cells whose distance lies in one
band ``[b, b + 1)`` cannot improve one another (a move from one of them adds >= 1). Once the
bands below are done, each cell of band b has its final distance, in any order. A cell's
improvement from band b lands in band b + 1 or b + 2 (a move costs under 2), so three
bands are open at a time, each a plain array (Dial's buckets, widened to the least move
cost). O(cells), 12 bytes a cell plus the fronts.

The values are bit-identical to scipy's on the same graph. A cell's distance is the least
of ``d(u) + w(u, v)`` over its neighbours ``u`` of lower distance, each a float64 sum; by
induction every ``d(u)`` is the same in both, and the least of the same numbers does not
depend on the order they are looked at (a neighbour in the same band cannot improve it).
``tests/test_distance_field.py`` holds the sparse-graph reference and checks it.
"""

from __future__ import annotations

import numba
import numpy as np

from usv_guidance.planners.astar import _MOVES   # the same moves and costs as A*

_DX = np.array([m[0] for m in _MOVES], dtype=np.int64)
_DY = np.array([m[1] for m in _MOVES], dtype=np.int64)
_COST = np.array([m[2] for m in _MOVES], dtype=float)


@numba.njit(cache=True, nogil=True)
def _push(buckets, counts, slot, v):
    b = buckets[slot]
    if counts[slot] == len(b):          # grow: a bucket holds one band's front, not the chart
        grown = np.empty(2 * len(b), dtype=np.int32)
        grown[:len(b)] = b
        buckets[slot] = grown
        b = grown
    b[counts[slot]] = v
    counts[slot] += 1


@numba.njit(cache=True, nogil=True)
def _dijkstra8(free, gx, gy, dxs, dys, costs):
    w, h = free.shape
    n = w * h
    dist = np.full(n, np.inf)
    queued = np.full(n, -1, dtype=np.int32)    # the band a cell was last queued in
    first = min(n, 4096)
    buckets = [np.empty(first, dtype=np.int32), np.empty(first, dtype=np.int32), np.empty(first, dtype=np.int32)]
    counts = np.zeros(3, dtype=np.int64)
    start = gx * h + gy
    dist[start] = 0.0
    queued[start] = 0
    _push(buckets, counts, 0, start)
    band = 0
    while counts[0] + counts[1] + counts[2] > 0:
        slot = band % 3
        cells = buckets[slot]
        for i in range(counts[slot]):
            u = cells[i]
            du = dist[u]
            if int(du) != band:          # improved into an earlier band since: already settled
                continue
            ux = u // h
            uy = u - ux * h
            for k in range(8):
                dx = dxs[k]
                dy = dys[k]
                vx = ux + dx
                vy = uy + dy
                if vx < 0 or vx >= w or vy < 0 or vy >= h or not free[vx, vy]:
                    continue
                if dx != 0 and dy != 0 and (not free[ux + dx, uy] or not free[ux, uy + dy]):
                    continue
                v = vx * h + vy
                nd = du + costs[k]
                if nd < dist[v]:
                    dist[v] = nd
                    target = int(nd)             # band + 1 or band + 2: 1 <= cost < 2
                    if queued[v] != target:
                        queued[v] = target
                        _push(buckets, counts, target % 3, v)
        counts[slot] = 0
        band += 1
    return dist.reshape(w, h)


def distance_field_cells(occupied: np.ndarray, goal_cell: tuple[int, int]) -> np.ndarray:
    """Shortest 8-connected path length (cells) from every cell of the ``occupied`` [W, H]
    array to ``goal_cell``; ``inf`` where unreachable, everywhere when the goal is off the
    grid or occupied."""
    occupied = np.asarray(occupied, dtype=bool)
    w, h = occupied.shape
    gx, gy = int(goal_cell[0]), int(goal_cell[1])
    if not (0 <= gx < w and 0 <= gy < h) or occupied[gx, gy]:
        return np.full((w, h), np.inf)
    return _dijkstra8(np.ascontiguousarray(~occupied), gx, gy, _DX, _DY, _COST)


def warm() -> float:
    """Compile (the first run on a machine, ~2 s) or load from numba's cache (~0.3 s) the
    kernel now, before a control loop starts; returns the seconds it took."""
    import time

    t0 = time.perf_counter()
    distance_field_cells(np.zeros((2, 2), dtype=bool), (0, 0))
    return time.perf_counter() - t0
