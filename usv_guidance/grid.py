"""Occupancy grid of the static environment (paper Sec. 2.2).

Cells are squares of ``cell_size_m``; cell ``(ix, iy)`` covers east
``[origin_e + ix*c, origin_e + (ix+1)*c)`` and north likewise. ``occupied[ix, iy]``
is the paper's binary "1 = obstacle" map.

Obstacle distances come from one Euclidean distance transform of the map,
computed once after the last change (scipy's feature transform gives, for each
cell, the nearest occupied cell); a query is then an index lookup plus the exact
distance from the point to that cell's square. No query ever scans the list of
obstacles.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np

from usv_guidance.kernels import (nearest_square_point, obstacle_distance, on_rocks, proven_clearance,
                                  segments_free)


def _paired(a: np.ndarray, b: np.ndarray):
    """Two coordinate arrays of one shape: broadcast against each other and copied where they
    differ (a broadcast view is read-only, a kernel argument of its own type)."""
    if a.shape == b.shape:
        return a, b
    return tuple(np.array(x) for x in np.broadcast_arrays(a, b))


def inflate_cells(occ: np.ndarray, margin_m: float, cell_size_m: float) -> np.ndarray:
    """Every cell within ``margin_m`` of an occupied one (centre to centre, half a cell of
    slack: a margin of one cell takes the eight neighbours' edge-sharers), as a new array."""
    if margin_m > 0 and occ.any():
        from scipy import ndimage

        return occ | (ndimage.distance_transform_edt(~occ) * cell_size_m <= margin_m + 0.5 * cell_size_m)
    return occ.copy()


class OccupancyGrid:
    """Binary occupancy grid with fast obstacle-distance and segment queries."""

    def __init__(
        self,
        width: int,
        height: int,
        cell_size_m: float = 1.0,
        origin_m: tuple[float, float] = (0.0, 0.0),
    ) -> None:
        if width < 1 or height < 1:
            raise ValueError("grid width and height must be at least one cell")
        if not cell_size_m > 0:
            raise ValueError("cell_size_m must be positive")
        self.width = int(width)
        self.height = int(height)
        self.cell_size_m = float(cell_size_m)
        self.origin_m = (float(origin_m[0]), float(origin_m[1]))
        self.occupied = np.zeros((self.width, self.height), dtype=bool)
        self._nearest: tuple[np.ndarray, np.ndarray] | None = None
        self._pad_cache: dict | None = None

    @classmethod
    def from_array(cls, occupied, cell_size_m: float = 1.0, origin_m: tuple[float, float] = (0.0, 0.0)) -> "OccupancyGrid":
        """A grid from a boolean array indexed ``[ix, iy]`` (copied)."""
        occ = np.asarray(occupied, dtype=bool)
        if occ.ndim != 2:
            raise ValueError("occupied must be a 2-D array indexed [ix, iy]")
        grid = cls(occ.shape[0], occ.shape[1], cell_size_m, origin_m)
        grid.occupied = occ.copy()
        return grid

    # --- frames --------------------------------------------------------------
    @property
    def size_m(self) -> tuple[float, float]:
        return self.width * self.cell_size_m, self.height * self.cell_size_m

    def world2cellf(self, east_m, north_m):
        """Continuous cell coordinates (cells) of world points (vectorised)."""
        if isinstance(east_m, (int, float)) and isinstance(north_m, (int, float)):
            return ((east_m - self.origin_m[0]) / self.cell_size_m, (north_m - self.origin_m[1]) / self.cell_size_m)
        return (
            (np.asarray(east_m, dtype=float) - self.origin_m[0]) / self.cell_size_m,
            (np.asarray(north_m, dtype=float) - self.origin_m[1]) / self.cell_size_m,
        )

    def world2cell(self, east_m: float, north_m: float) -> tuple[int, int]:
        """Index of the cell that contains a world point (may lie outside the grid)."""
        fx, fy = self.world2cellf(east_m, north_m)
        return int(math.floor(fx)), int(math.floor(fy))

    def cell2world(self, ix, iy):
        """World coordinates of the centre of cell(s) ``(ix, iy)``."""
        return (
            self.origin_m[0] + (np.asarray(ix, dtype=float) + 0.5) * self.cell_size_m,
            self.origin_m[1] + (np.asarray(iy, dtype=float) + 0.5) * self.cell_size_m,
        )

    def cell_indices(self, fx, fy):
        """Indices (arrays) of the cells that contain the points at cell coordinates ``fx``/``fy``,
        clamped to the grid: a point off it takes the nearest edge cell."""
        ix = np.minimum(np.maximum(np.floor(fx).astype(int), 0), self.width - 1)
        iy = np.minimum(np.maximum(np.floor(fy).astype(int), 0), self.height - 1)
        return ix, iy

    def in_bounds_cell(self, ix, iy):
        return (ix >= 0) & (ix < self.width) & (iy >= 0) & (iy < self.height)

    def contains(self, east_m, north_m):
        """True where a world point lies on the grid (vectorised)."""
        fx, fy = self.world2cellf(east_m, north_m)
        return (fx >= 0) & (fx < self.width) & (fy >= 0) & (fy < self.height)

    def is_occupied(self, east_m, north_m):
        """True where a world point lies in an occupied cell; off-grid points are free water."""
        if isinstance(east_m, (int, float)) and isinstance(north_m, (int, float)):   # one point: no arrays
            ix, iy = self.world2cell(east_m, north_m)
            return 0 <= ix < self.width and 0 <= iy < self.height and bool(self.occupied[ix, iy])
        east, north = _paired(np.asarray(east_m, dtype=float), np.asarray(north_m, dtype=float))
        hit = on_rocks(self.occupied, np.ravel(east), np.ravel(north), self.origin_m, self.cell_size_m).reshape(east.shape)
        return bool(hit) if hit.ndim == 0 else hit

    # --- marking ---------------------------------------------------------------
    def _changed(self) -> None:
        self._nearest = None
        self._pad_cache = None

    def mark_cells(self, cells: Iterable[Sequence[int]]) -> "OccupancyGrid":
        """Mark cells ``[ix, iy]`` occupied; cells off the grid are an error."""
        arr = np.asarray(list(cells) if not isinstance(cells, np.ndarray) else cells).reshape(-1, 2)
        if arr.size:
            ix, iy = arr[:, 0], arr[:, 1]
            off = ~self.in_bounds_cell(ix, iy)
            if off.any():
                k = int(np.argmax(off))
                raise ValueError(f"cell [{ix[k]}, {iy[k]}] is outside the {self.width} x {self.height} grid")
            self.occupied[ix.astype(int), iy.astype(int)] = True
        self._changed()
        return self

    def _cell_centres(self):
        ix, iy = np.meshgrid(np.arange(self.width), np.arange(self.height), indexing="ij")
        return self.cell2world(ix, iy)

    def mark_points(self, points_m: Iterable[Sequence[float]]) -> "OccupancyGrid":
        """Mark the cells that contain world points (points off the grid are ignored)."""
        pts = np.asarray(list(points_m) if not isinstance(points_m, np.ndarray) else points_m, dtype=float).reshape(-1, 2)
        if len(pts):
            fx, fy = self.world2cellf(pts[:, 0], pts[:, 1])
            ix, iy = np.floor(fx).astype(int), np.floor(fy).astype(int)
            ok = self.in_bounds_cell(ix, iy)
            self.occupied[ix[ok], iy[ok]] = True
        self._changed()
        return self

    def mark_circle(self, centre_m: Sequence[float], radius_m: float) -> "OccupancyGrid":
        """Mark every cell whose square intersects the disc (conservative for obstacles)."""
        cx, cy = self.world2cellf(centre_m[0], centre_m[1])
        r = radius_m / self.cell_size_m
        # only the disc's bounding box can hold a cell it touches (one cell of slack each way):
        # a 2000 x 2000 chart with a thousand islets took 110 s and 157 MB a disc over the
        # whole grid
        if math.isfinite(cx) and math.isfinite(cy) and math.isfinite(r):
            x0, x1 = max(0, math.floor(cx - r) - 1), min(self.width, math.ceil(cx + r) + 2)
            y0, y1 = max(0, math.floor(cy - r) - 1), min(self.height, math.ceil(cy + r) + 2)
        else:
            x0, x1, y0, y1 = 0, self.width, 0, self.height
        if x0 < x1 and y0 < y1:
            ix = np.arange(x0, x1)[:, None]
            iy = np.arange(y0, y1)[None, :]
            # distance from the disc centre to the nearest point of each cell square
            dx = np.maximum(np.maximum(ix - cx, 0.0), cx - (ix + 1))
            dy = np.maximum(np.maximum(iy - cy, 0.0), cy - (iy + 1))
            self.occupied[x0:x1, y0:y1] |= dx * dx + dy * dy <= r * r
        self._changed()
        return self

    def _segment_cells(self, a_m, b_m) -> tuple[np.ndarray, np.ndarray]:
        """Every cell the segment from ``a_m`` to ``b_m`` passes through, exactly: the segment is
        cut where it crosses a cell boundary, and each piece's midpoint names its cell (samples
        along the edge miss a cell whose corner the edge only clips)."""
        fx, fy = self.world2cellf(np.array([a_m[0], b_m[0]], dtype=float), np.array([a_m[1], b_m[1]], dtype=float))
        ts = [np.array([0.0, 1.0])]
        for f, n in ((fx, self.width), (fy, self.height)):
            d = f[1] - f[0]
            if d != 0.0:
                # only the boundaries on the grid matter: the pieces beyond it name no cell of it
                # (and an edge of 10^100 cells must not make 10^100 of them)
                lo, hi = max(min(f), -1.0), min(max(f), n + 1.0)
                k = np.arange(math.floor(lo) + 1, math.ceil(hi)) if lo < hi else np.zeros(0)
                ts.append((k - f[0]) / d)
        t = np.unique(np.concatenate(ts))
        mid = np.concatenate([t, 0.5 * (t[:-1] + t[1:])])
        x, y = fx[0] + mid * (fx[1] - fx[0]), fy[0] + mid * (fy[1] - fy[0])
        x, y = np.clip(x, -1.0, self.width), np.clip(y, -1.0, self.height)   # off the grid stays off it
        return np.floor(x).astype(int), np.floor(y).astype(int)

    def mark_polygon(self, vertices_m: Sequence[Sequence[float]], *, inside: bool = True) -> "OccupancyGrid":
        """Mark cells whose centre lies inside (``inside=True``) or outside the polygon.

        Cells that the polygon's edges cross are marked too when marking the inside,
        so that a thin obstacle is never lost between cell centres.
        """
        from matplotlib.path import Path  # point-in-polygon, well tested

        verts = np.asarray(vertices_m, dtype=float)
        if verts.ndim != 2 or verts.shape[0] < 3 or verts.shape[1] != 2:
            raise ValueError("a polygon needs at least three [east, north] vertices")
        ce, cn = self._cell_centres()
        centres_in = Path(verts).contains_points(np.column_stack([ce.ravel(), cn.ravel()]))
        centres_in = centres_in.reshape(self.width, self.height)
        if inside:
            mask = centres_in
            closed = np.vstack([verts, verts[:1]])
            for a, b in zip(closed[:-1], closed[1:]):
                ix, iy = self._segment_cells(a, b)
                ok = self.in_bounds_cell(ix, iy)
                mask[ix[ok], iy[ok]] = True
        else:
            mask = ~centres_in
        self.occupied |= mask
        self._changed()
        return self

    # --- queries ---------------------------------------------------------------
    def _nearest_obstacle_cells(self) -> tuple[np.ndarray, np.ndarray]:
        if self._nearest is None:
            if self.occupied.any():
                from scipy import ndimage   # here, not at import: 0.27 s of every CLI call

                # the nearest rock of each cell only: no float64 distance map beside it (32 MB at 2000^2)
                idx = ndimage.distance_transform_edt(~self.occupied, return_distances=False, return_indices=True)
                self._nearest = (idx[0], idx[1])
            else:
                # no rocks: an empty map of the transform's own index type and rank
                self._nearest = (np.empty((0, 0), np.int32), np.empty((0, 0), np.int32))
        return self._nearest

    def nearest_obstacle_point_cells(self, fx, fy):
        """Nearest point (cell coordinates) of the occupied cell nearest to each query point's cell.

        Returns ``(ox, oy)``; ``inf`` on an empty map. Points off the grid are measured
        from the nearest edge cell.
        """
        fx = np.asarray(fx, dtype=float)
        fy = np.asarray(fy, dtype=float)
        nx, ny = self._nearest_obstacle_cells()
        if nx.size == 0:
            return np.full(np.shape(fx), np.inf), np.full(np.shape(fy), np.inf)
        return nearest_square_point(fx, fy, nx, ny)

    def _padded(self, r: int) -> np.ndarray:
        """The occupancy with ``r`` free cells of padding round it (the exact scan's window)."""
        pad = self._pad_cache.get(r) if self._pad_cache is not None else None
        if pad is None:
            pad = np.pad(self.occupied, r, constant_values=False)
            self._pad_cache = {**(self._pad_cache or {}), r: pad}
        return pad

    def obstacle_distance_cells(self, fx, fy, exact_within_cells: int = 3):
        """Distance in cells from continuous cell coordinates to the nearest obstacle square.

        Exact wherever an obstacle lies within ``exact_within_cells`` (a scan of that
        small window around each point that the distance transform says may be that
        close); farther away it is the distance to the occupied cell nearest to the
        point's own cell (the distance transform), an upper bound. 0 inside an
        obstacle, ``inf`` on an empty map. The upper bound overestimates by at most
        1.5 sqrt(2) cells (three hops of at most half a cell diagonal between point, cell
        centres and squares): only points with far < r + 2.13 can have an obstacle within
        r, and only they are scanned (``kernels.obstacle_distance``).
        """
        scalar = np.ndim(fx) == 0 and np.ndim(fy) == 0
        fx = np.atleast_1d(np.asarray(fx, dtype=float))
        fy = np.atleast_1d(np.asarray(fy, dtype=float))
        fx, fy = _paired(fx, fy)
        nx, ny = self._nearest_obstacle_cells()
        if nx.size == 0:
            d = np.full(fx.shape, np.inf)
        else:
            r = max(int(exact_within_cells), 0)
            d = obstacle_distance(np.ascontiguousarray(fx).ravel(), np.ascontiguousarray(fy).ravel(), nx, ny,
                                  self._padded(r), r).reshape(fx.shape)
        return float(d[0]) if scalar else d

    def obstacle_clearance_cells(self, fx, fy, exact_within_cells: int = 3):
        """A radius (cells) around each point that is proven free of obstacles: exact where an
        obstacle lies within ``exact_within_cells``, and beyond that never more than the
        true distance.

        Farther out, ``obstacle_distance_cells`` is the distance to the occupied cell whose
        centre is nearest the point's own cell centre, which can exceed the true distance
        by up to ``FAR_OVERESTIMATE_CELLS``. With p the point, c its cell centre
        (|p - c| <= sqrt(2)/2), q the true nearest obstacle point at distance D on a square
        with centre s (|q - s| <= sqrt(2)/2), and o the centre the distance transform picks
        (|c - o| <= |c - s|): far <= |p - o| <= |p - c| + |c - s| <= D + 1.5 sqrt(2).
        So ``max(r, far - 1.5 sqrt(2))`` is a lower bound; there, no obstacle lies within r.
        This is what a test of "is this disc free?" must use."""
        d = np.asarray(self.obstacle_distance_cells(fx, fy, exact_within_cells), dtype=float)
        r = float(max(int(exact_within_cells), 0))
        safe = proven_clearance(d, r)
        return float(safe) if np.ndim(safe) == 0 else safe

    def obstacle_distance_m(self, east_m, north_m):
        """Distance in metres from world points to the nearest obstacle (see above)."""
        fx, fy = self.world2cellf(east_m, north_m)
        return self.obstacle_distance_cells(fx, fy) * self.cell_size_m

    def segments_free_cells(self, fx0: float, fy0: float, fx1, fy1, *, allow_off_grid: bool = False):
        """For segments from one start to many ends (cell coordinates): True where no occupied cell is touched.

        Exact cell traversal (``kernels.segments_free``): each segment is sampled at most half
        a cell apart, so consecutive samples lie in the same or adjacent cells; where a step
        is diagonal, the side cell that the segment really crosses is found from where it
        cuts the two cell borders (both when it runs through the corner). With
        ``allow_off_grid`` False, a segment that leaves the grid is not free.
        """
        fx1 = np.atleast_1d(np.asarray(fx1, dtype=float))
        fy1 = np.atleast_1d(np.asarray(fy1, dtype=float))
        fx1, fy1 = _paired(fx1, fy1)
        fx1, fy1 = np.ascontiguousarray(fx1).ravel(), np.ascontiguousarray(fy1).ravel()
        return segments_free(self.occupied, float(fx0), float(fy0), fx1, fy1, allow_off_grid)

    def segment_free(self, start_m: Sequence[float], end_m: Sequence[float], *, allow_off_grid: bool = False) -> bool:
        """One segment (world metres): True when it touches no occupied cell (and stays on the grid).

        Exact cell-by-cell traversal (Amanatides & Woo); a segment through a cell corner
        touches both side cells. Same answer as :meth:`segments_free_cells`.
        """
        c = self.cell_size_m
        x0 = (start_m[0] - self.origin_m[0]) / c
        y0 = (start_m[1] - self.origin_m[1]) / c
        x1 = (end_m[0] - self.origin_m[0]) / c
        y1 = (end_m[1] - self.origin_m[1]) / c
        w, h = self.width, self.height
        occ = self.occupied
        ix, iy = math.floor(x0), math.floor(y0)
        ex, ey = math.floor(x1), math.floor(y1)
        dx, dy = x1 - x0, y1 - y0
        sx = 1 if dx > 0 else -1
        sy = 1 if dy > 0 else -1
        tdx = abs(1.0 / dx) if dx else math.inf
        tdy = abs(1.0 / dy) if dy else math.inf
        tx = ((ix + 1 - x0) if dx > 0 else (x0 - ix)) * tdx if dx else math.inf
        ty = ((iy + 1 - y0) if dy > 0 else (y0 - iy)) * tdy if dy else math.inf

        def blocked(cx: int, cy: int) -> bool:
            if 0 <= cx < w and 0 <= cy < h:
                return bool(occ[cx, cy])
            return not allow_off_grid

        if blocked(ix, iy):
            return False
        for _ in range(abs(ex - ix) + abs(ey - iy) + 2):
            if ix == ex and iy == ey:
                return True
            if abs(tx - ty) < 1e-12 and tx <= 1.0:  # through a corner: both side cells count
                if blocked(ix + sx, iy) or blocked(ix, iy + sy):
                    return False
                ix += sx
                iy += sy
                tx += tdx
                ty += tdy
            elif tx < ty:
                if tx > 1.0:
                    return True
                ix += sx
                tx += tdx
            else:
                if ty > 1.0:
                    return True
                iy += sy
                ty += tdy
            if blocked(ix, iy):
                return False
        return True

    def free_cells(self) -> np.ndarray:
        return np.argwhere(~self.occupied)

    def copy(self) -> "OccupancyGrid":
        other = OccupancyGrid(self.width, self.height, self.cell_size_m, self.origin_m)
        other.occupied = self.occupied.copy()
        return other
