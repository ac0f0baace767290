"""Chart features onto grid cells: the three compiled loops that rasterise vector geometry
(numba; each the one definition of its rule, run uncompiled through ``.py_func`` in tests).

Coordinates are the grid's continuous cell coordinates (``OccupancyGrid.world2cellf``): cell
``(i, j)`` covers ``[i, i + 1) x [j, j + 1)`` and its centre is ``(i + 0.5, j + 0.5)``.

* ``fill_polygons``: the cells whose centre lies inside a polygon (even-odd over all its
  rings, so holes stay open), one scanline per row of centres, the edges' crossings bucketed
  by row. A centre on an edge belongs to the cell right of a crossing (half-open spans), so
  two polygons that share an edge never both miss a centre on it.
* ``mark_paths``: every cell a polyline passes through, exactly (a walk from cell border to
  cell border; through a corner both side cells count), as ``OccupancyGrid.segment_free``
  tests a segment.
* ``mark_points``: the cell holding each point.

Cells off the grid are skipped. A NaN coordinate marks nothing.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def fill_polygons(occ, x, y, ring_start, poly_ring):
    """Mark ``occ[i, j]`` where centre (i + .5, j + .5) is inside a polygon. Vertices ``x``, ``y``
    (closed rings: last == first); ring r is ``x[ring_start[r]:ring_start[r + 1]]``; polygon p
    is rings ``poly_ring[p]:poly_ring[p + 1]``.

    Each edge gives its crossing to the rows of centres it spans (a centre row j at y = j + .5
    is crossed by an edge from ya to yb when min <= y < max: half-open, so a vertex on a row is
    counted once), bucketed by row: the cost is the edges plus the crossings plus the cells,
    not rows x edges."""
    w, h = occ.shape
    for p in range(len(poly_ring) - 1):
        r0, r1 = poly_ring[p], poly_ring[p + 1]
        v0, v1 = ring_start[r0], ring_start[r1]
        if v1 <= v0:
            continue
        ymin, ymax = np.inf, -np.inf
        for v in range(v0, v1):
            if y[v] < ymin:
                ymin = y[v]
            if y[v] > ymax:
                ymax = y[v]
        if not (ymin <= ymax):
            continue
        j0 = max(0, int(math.ceil(ymin - 0.5)))
        j1 = min(h - 1, int(math.floor(ymax - 0.5)))
        if j1 < j0:
            continue
        rows = j1 - j0 + 1
        count = np.zeros(rows + 1, dtype=np.int64)
        # pass 1: how many crossings each row gets
        for r in range(r0, r1):
            for v in range(ring_start[r], ring_start[r + 1] - 1):
                lo, hi = min(y[v], y[v + 1]), max(y[v], y[v + 1])
                a = max(j0, int(math.ceil(lo - 0.5)))
                b = min(j1, int(math.ceil(hi - 0.5)) - 1)
                for j in range(a, b + 1):
                    count[j - j0 + 1] += 1
        for k in range(rows):
            count[k + 1] += count[k]
        xs = np.empty(count[rows])
        fill = count[:rows].copy()
        # pass 2: the crossings, row by row
        for r in range(r0, r1):
            for v in range(ring_start[r], ring_start[r + 1] - 1):
                ya, yb = y[v], y[v + 1]
                lo, hi = min(ya, yb), max(ya, yb)
                a = max(j0, int(math.ceil(lo - 0.5)))
                b = min(j1, int(math.ceil(hi - 0.5)) - 1)
                for j in range(a, b + 1):
                    yc = j + 0.5
                    xs[fill[j - j0]] = x[v] + (yc - ya) * (x[v + 1] - x[v]) / (yb - ya)
                    fill[j - j0] += 1
        for k in range(rows):
            seg = xs[count[k]:count[k + 1]]
            seg.sort()
            j = j0 + k
            for m in range(0, len(seg) - 1, 2):
                # centres i + 0.5 in [seg[m], seg[m + 1])
                i0 = max(0, int(math.ceil(seg[m] - 0.5)))
                i1 = min(w, int(math.ceil(seg[m + 1] - 0.5)))
                for i in range(i0, i1):
                    occ[i, j] = True


@numba.njit(cache=True, nogil=True)
def _mark(occ, i, j):
    if 0 <= i < occ.shape[0] and 0 <= j < occ.shape[1]:
        occ[i, j] = True


@numba.njit(cache=True, nogil=True)
def mark_paths(occ, x, y, path_start):
    """Mark every cell each segment of each path touches; path q is vertices
    ``path_start[q]:path_start[q + 1]``."""
    w, h = occ.shape
    for q in range(len(path_start) - 1):
        for v in range(path_start[q], path_start[q + 1] - 1):
            x0, y0, x1, y1 = x[v], y[v], x[v + 1], y[v + 1]
            if not (math.isfinite(x0) and math.isfinite(y0) and math.isfinite(x1) and math.isfinite(y1)):
                continue
            if max(x0, x1) < 0 or max(y0, y1) < 0 or min(x0, x1) >= w or min(y0, y1) >= h:
                continue
            ix, iy = int(math.floor(x0)), int(math.floor(y0))
            ex, ey = int(math.floor(x1)), int(math.floor(y1))
            dx, dy = x1 - x0, y1 - y0
            sx = 1 if dx > 0 else -1
            sy = 1 if dy > 0 else -1
            tdx = abs(1.0 / dx) if dx != 0 else np.inf
            tdy = abs(1.0 / dy) if dy != 0 else np.inf
            tx = (((ix + 1 - x0) if dx > 0 else (x0 - ix)) * tdx) if dx != 0 else np.inf
            ty = (((iy + 1 - y0) if dy > 0 else (y0 - iy)) * tdy) if dy != 0 else np.inf
            _mark(occ, ix, iy)
            for _ in range(abs(ex - ix) + abs(ey - iy) + 2):
                if ix == ex and iy == ey:
                    break
                if abs(tx - ty) < 1e-12 and tx <= 1.0:     # through a corner: both side cells
                    _mark(occ, ix + sx, iy)
                    _mark(occ, ix, iy + sy)
                    ix += sx
                    iy += sy
                    tx += tdx
                    ty += tdy
                elif tx < ty:
                    if tx > 1.0:
                        break
                    ix += sx
                    tx += tdx
                else:
                    if ty > 1.0:
                        break
                    iy += sy
                    ty += tdy
                _mark(occ, ix, iy)


@numba.njit(cache=True, nogil=True)
def mark_points(occ, x, y):
    for k in range(len(x)):
        if math.isfinite(x[k]) and math.isfinite(y[k]):
            _mark(occ, int(math.floor(x[k])), int(math.floor(y[k])))


def warm() -> None:
    """Compile (or load from numba's cache) the three loops on tiny inputs."""
    occ = np.zeros((3, 3), dtype=bool)
    ring = np.array([0.2, 2.8, 2.8, 0.2, 0.2]), np.array([0.2, 0.2, 2.8, 2.8, 0.2])
    fill_polygons(occ, ring[0], ring[1], np.array([0, 5], dtype=np.int64), np.array([0, 1], dtype=np.int64))
    mark_paths(occ, ring[0], ring[1], np.array([0, 5], dtype=np.int64))
    mark_points(occ, ring[0], ring[1])
