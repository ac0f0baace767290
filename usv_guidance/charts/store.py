"""The chart in a mission's local frame: features in an STRtree, point queries, leg checks,
and rasterising any window of cells for the planner.

``ChartStore`` holds the features of ``rules.chart_features`` projected into a
``geo.LocalFrame`` (east/north metres). Nothing is rasterised until a grid asks: a window
of a few million cells is filled from the features its box touches only
(``charts.raster``), so a cell of any size costs what the window costs, and memory is
the vectors' plus the window's.

What the planner's grid holds (``rasterise``): every cell whose centre is on land, in shallow
water or in no charted area; every cell that the edge of a land or shallow area passes
through (so a shoal thinner than a cell is not lost between centres); every cell a hazard
touches (its area, its line, or the cell holding its point).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from usv_guidance.charts.enc import ChartError
from usv_guidance.charts.rules import SEVERITY, UNCHARTED, WATER, ChartFeatures
from usv_guidance.geo import LocalFrame

HAZARD_RADIUS_M = 10.0


@dataclass(frozen=True)
class PointClass:
    """What the chart says at a point: ``klass`` (land, shallow, hazard, water, uncharted),
    ``detail`` (the depth range or the object), ``skin`` (the class of the
    skin-of-the-earth area alone, hazards aside) and ``feature`` (index, or -1)."""

    klass: str
    detail: str
    skin: str
    feature: int


@dataclass(frozen=True)
class Crossing:
    """Where a leg first meets a feature that is no water: the distance along it, the point
    (east, north), the feature's index."""

    along_m: float
    point_m: tuple[float, float]
    feature: int


def _polygon_arrays(geoms):
    """Vertices and ring/polygon offsets of polygonal geometries, for ``raster.fill_polygons``."""
    import shapely

    parts = shapely.get_parts(geoms)
    parts = parts[np.isin(shapely.get_type_id(parts), (3,))]
    rings, ring_poly = shapely.get_rings(parts, return_index=True)
    xy, ring_of = shapely.get_coordinates(rings, return_index=True)
    ring_start = np.searchsorted(ring_of, np.arange(len(rings) + 1)).astype(np.int64)
    poly_ring = np.searchsorted(ring_poly, np.arange(len(parts) + 1)).astype(np.int64)
    return np.ascontiguousarray(xy[:, 0]), np.ascontiguousarray(xy[:, 1]), ring_start, poly_ring, rings


def _path_arrays(lines):
    import shapely

    xy, of = shapely.get_coordinates(lines, return_index=True)
    start = np.searchsorted(of, np.arange(len(lines) + 1)).astype(np.int64)
    return np.ascontiguousarray(xy[:, 0]), np.ascontiguousarray(xy[:, 1]), start


class ChartStore:
    """The features of a chart in ``frame``; ``hazard_radius_m`` is the footprint given to a
    charted point or line danger in queries and leg checks (a rock's charted position is a
    point, the rock is not)."""

    def __init__(self, features: ChartFeatures, frame: LocalFrame, *, hazard_radius_m: float = HAZARD_RADIUS_M):
        import shapely

        self.features = features
        self.frame = frame
        self.hazard_radius_m = float(hazard_radius_m)

        def to_m(coords):
            e, n = frame.geodetic2enu(coords[:, 1], coords[:, 0])
            return np.column_stack([e, n])

        self.geoms_m = shapely.transform(features.geoms, to_m)
        self.tree = shapely.STRtree(self.geoms_m)
        self.polygonal = np.isin(shapely.get_type_id(self.geoms_m), (3, 6))
        self.skin = features.skin & self.polygonal
        self.blocks = features.klass != WATER    # no water: land, shallow, hazard
        self.severity = np.array([SEVERITY[k] for k in features.klass])

    # --- extent -------------------------------------------------------------------
    def bounds_m(self) -> tuple[float, float, float, float]:
        """(west, south, east, north) of the charted areas, metres."""
        import shapely

        return tuple(float(v) for v in shapely.total_bounds(self.geoms_m[self.skin]))

    def covers_m(self, lo_m, hi_m) -> bool:
        """True when the box from ``lo_m`` to ``hi_m`` overlaps a charted area."""
        import shapely

        box = shapely.box(lo_m[0], lo_m[1], hi_m[0], hi_m[1])
        return bool(np.any(self.skin[self.tree.query(box, predicate="intersects")]))

    # --- queries ------------------------------------------------------------------
    def classify_m(self, east_m, north_m) -> list[PointClass]:
        """The chart's word at each point (arrays of east, north metres)."""
        import shapely

        pts = shapely.points(np.asarray(east_m, dtype=float), np.asarray(north_m, dtype=float))
        pts = np.atleast_1d(pts)
        best_skin = np.full(len(pts), -1)
        inside = self.tree.query(pts, predicate="within")
        near = self.tree.query(pts, predicate="dwithin", distance=self.hazard_radius_m)
        best = np.full(len(pts), -1)
        sev = self.severity

        def better(cur, k):
            return cur < 0 or sev[k] > sev[cur]

        for p, k in zip(*inside):
            if self.skin[k] and better(best_skin[p], k):
                best_skin[p] = k
        for p, k in zip(*near):
            if not self.skin[k] and self.blocks[k] and better(best[p], k):
                best[p] = k
        out = []
        f = self.features
        for p in range(len(pts)):
            s = best_skin[p]
            skin = f.klass[s] if s >= 0 else UNCHARTED
            b = best[p]
            if b >= 0 and SEVERITY[f.klass[b]] > SEVERITY[skin]:
                out.append(PointClass(str(f.klass[b]), str(f.detail[b]), skin, int(b)))
            elif s >= 0:
                out.append(PointClass(skin, str(f.detail[s]), skin, int(s)))
            else:
                out.append(PointClass(UNCHARTED, "outside every charted area", UNCHARTED, -1))
        return out

    def classify_deg(self, lat_deg, lon_deg) -> list[PointClass]:
        e, n = self.frame.geodetic2enu(np.asarray(lat_deg, dtype=float), np.asarray(lon_deg, dtype=float))
        return self.classify_m(e, n)

    def crossings(self, a_m, b_m) -> list[Crossing]:
        """Every feature that is no water met by the straight leg from ``a_m`` to ``b_m``, in
        the order the leg meets them (first entry point), charted edges included; leaving the
        charted areas counts as meeting an uncharted gap (feature -1)."""
        import shapely

        line = shapely.linestrings([a_m, b_m]) if tuple(a_m) != tuple(b_m) else shapely.points(a_m)
        out = []
        for k in self.tree.query(line, predicate="dwithin", distance=self.hazard_radius_m):
            if not self.blocks[k]:
                continue
            g = self.geoms_m[k]
            if not (self.skin[k] or self.polygonal[k]):
                g = shapely.buffer(g, self.hazard_radius_m, quad_segs=4)
            hit = shapely.intersection(line, g)
            if shapely.is_empty(hit):
                continue
            out.append(self._entry(line, hit, int(k)))
        skins = self.tree.query(line, predicate="intersects")
        charted = shapely.union_all(self.geoms_m[skins[self.skin[skins]]]) if len(skins) else None
        gap = line if charted is None else shapely.difference(line, charted)
        if not shapely.is_empty(gap) and shapely.length(gap) > 1e-6 * max(shapely.length(line), 1.0):
            out.append(self._entry(line, gap, -1))
        return sorted(out, key=lambda c: (c.along_m, -1 if c.feature < 0 else -int(self.severity[c.feature])))

    @staticmethod
    def _entry(line, hit, k: int) -> Crossing:
        import shapely

        xy = shapely.get_coordinates(hit)
        is_line = shapely.get_type_id(line) == 1
        along = shapely.line_locate_point(line, shapely.points(xy)) if is_line else np.zeros(len(xy))
        i = int(np.argmin(along))
        return Crossing(float(along[i]), (float(xy[i, 0]), float(xy[i, 1])), k)

    def describe(self, k: int) -> tuple[str, str]:
        """(class, detail) of feature ``k`` (-1: the uncharted gap)."""
        if k < 0:
            return UNCHARTED, "no charted area"
        return str(self.features.klass[k]), str(self.features.detail[k])

    # --- the planner's cells ------------------------------------------------------
    def rasterise(self, width: int, height: int, cell_size_m: float, origin_m, *, edges: bool = True) -> np.ndarray:
        """A boolean ``[ix, iy]`` map of the window: True where the cell is no water for her
        (the module docstring says which). ``edges`` False leaves out the cells that the edges of
        areas only pass through (lines, a bridge's span, stay): an optimistic map, for sizing a
        window, never for sailing."""
        import shapely

        from usv_guidance.charts import raster

        c = float(cell_size_m)
        ox, oy = float(origin_m[0]), float(origin_m[1])
        occ = np.zeros((int(width), int(height)), dtype=bool)
        covered = np.zeros_like(occ)
        # one cell of slack: clipped edges then lie off the window
        box = (ox - c, oy - c, ox + (width + 1) * c, oy + (height + 1) * c)
        idx = self.tree.query(shapely.box(*box), predicate="intersects")
        if len(idx):
            geoms = shapely.clip_by_rect(self.geoms_m[idx], *box)
            keep = ~shapely.is_empty(geoms)
            idx, geoms = idx[keep], geoms[keep]
            geoms = shapely.transform(geoms, lambda xy: (xy - (ox, oy)) / c)   # cell coordinates
            skin, blocks, polygonal = self.skin[idx], self.blocks[idx], self.polygonal[idx]
            if skin.any():
                x, y, rs, pr, _ = _polygon_arrays(geoms[skin])
                raster.fill_polygons(covered, x, y, rs, pr)
            area = blocks & polygonal
            if area.any():
                x, y, rs, pr, rings = _polygon_arrays(geoms[area])
                raster.fill_polygons(occ, x, y, rs, pr)
                if edges:
                    raster.mark_paths(occ, x, y, rs)            # their edges, exactly
            lines = blocks & ~polygonal
            if lines.any():
                parts = shapely.get_parts(geoms[lines])
                kinds = shapely.get_type_id(parts)
                pts = parts[kinds == 0]
                if len(pts):
                    xy = shapely.get_coordinates(pts)
                    raster.mark_points(occ, np.ascontiguousarray(xy[:, 0]), np.ascontiguousarray(xy[:, 1]))
                paths = parts[(kinds == 1) | (kinds == 2)]
                if len(paths):
                    raster.mark_paths(occ, *_path_arrays(paths))
        return occ | ~covered


def frame_for(features: ChartFeatures) -> LocalFrame:
    """A local frame at the middle of the charted areas (for a chart read on its own)."""
    import shapely

    skin = features.geoms[features.skin]
    if not len(skin):
        raise ChartError("the cells hold no charted area (land or depth area)", source=features.cells.describe())
    w, s, e, n = shapely.total_bounds(skin)
    return LocalFrame(0.5 * (s + n), 0.5 * (w + e))


def chart_store(paths, vessel, frame: LocalFrame | None = None, **kw) -> ChartStore:
    """Read cells ``paths`` for ``vessel`` (``rules.ChartVessel``) into a store in ``frame``
    (default: centred on the chart)."""
    from usv_guidance.charts.rules import read_chart

    features = read_chart(paths, vessel)
    return ChartStore(features, frame or frame_for(features), **kw)
