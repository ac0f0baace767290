"""The chart drawn with S-52-like day colours: land in buff, depth bands in blues from the
shallowest to white deep water (the safety depth splits shallow from navigable), hazards
as symbols, and the route and tracks (lat/lon) when given. Axes are longitude and latitude,
with the aspect of the local parallel (a nautical chart's look, not a projection)."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection, PatchCollection  # noqa: E402
from matplotlib.patches import PathPatch  # noqa: E402
from matplotlib.path import Path as MplPath  # noqa: E402

from usv_guidance.charts.rules import HAZARD, LAND, ChartFeatures  # noqa: E402
from usv_guidance.sim.plot import save_png  # noqa: E402

# S-52 day palette, approximately: LANDA, DEPIT (drying), DEPVS (< safety), DEPMS, DEPMD, DEPDW
LAND_RGB = "#d9c7a0"
DRYING_RGB = "#a8c8a0"
SHALLOW_RGB = "#8cbfe6"
MEDIUM_RGB = "#b9dcf2"
DEEP_RGB = "#ffffff"


def _patch(geom, **kw):
    import shapely

    verts, codes = [], []
    for part in shapely.get_parts(geom):
        for ring in [part.exterior, *part.interiors]:
            xy = np.asarray(ring.coords)
            verts.append(xy)
            codes.append(np.r_[MplPath.MOVETO, np.full(len(xy) - 2, MplPath.LINETO), MplPath.CLOSEPOLY])
    return PathPatch(MplPath(np.concatenate(verts), np.concatenate(codes)), **kw)


def _depth_colour(d1: float, safety_m: float) -> str:
    if not math.isfinite(d1) or d1 < 0:
        return DRYING_RGB if math.isfinite(d1) else SHALLOW_RGB
    if d1 < safety_m:
        return SHALLOW_RGB
    return MEDIUM_RGB if d1 < 2 * safety_m else DEEP_RGB


def plot_chart(features: ChartFeatures, out_png: str | Path, *, bbox_deg=None, route_deg=None, tracks_deg=None,
               points_deg=None, title: str = "") -> Path:
    """Draw ``features`` into ``out_png``; ``bbox_deg`` = (south, west, north, east) crops it;
    ``route_deg`` is a list of (lat, lon) joined as legs; ``tracks_deg`` maps a label to (lat,
    lon) points; ``points_deg`` are points on their own (queries)."""
    import shapely

    f = features
    safety = f.vessel.safety_depth_m
    if bbox_deg is not None:
        s, w, n, e = bbox_deg
        keep = shapely.intersects(f.geoms, shapely.box(w, s, e, n))
    else:
        keep = np.ones(len(f), dtype=bool)
        w, s, e, n = shapely.total_bounds(f.geoms[f.skin])
    aspect = 1.0 / max(math.cos(math.radians(0.5 * (s + n))), 0.05)
    width_in = 9.0
    height_in = max(4.0, min(14.0, width_in * (n - s) * aspect / max(e - w, 1e-9)))
    fig, ax = plt.subplots(figsize=(width_in, height_in + 0.8), dpi=110)
    ax.set_facecolor(DEEP_RGB)
    patches = []
    for k in np.flatnonzero(keep & f.skin):
        colour = LAND_RGB if f.klass[k] == LAND else _depth_colour(f.depth_m[k], safety)
        patches.append(_patch(f.geoms[k], facecolor=colour, edgecolor="none"))
    ax.add_collection(PatchCollection(patches, match_original=True, zorder=1))
    # the safety contour: the edges of shallow areas
    shallow_edges = [np.asarray(r.coords) for k in np.flatnonzero(keep & f.skin & (f.klass != LAND))
                     if f.klass[k] != "water" for part in shapely.get_parts(f.geoms[k]) for r in [part.exterior]]
    ax.add_collection(LineCollection(shallow_edges, colors="#5a7fa0", linewidths=0.3, zorder=2))
    types = shapely.get_type_id(f.geoms)
    hz = keep & (f.klass == HAZARD)
    for kind, marker, label in ((0, "x", "danger (rock, wreck, obstruction, pile)"),):
        sel = hz & (types == kind)
        if sel.any():
            xy = shapely.get_coordinates(f.geoms[sel])
            ax.plot(xy[:, 0], xy[:, 1], marker, color="#c00080", ms=3.5, mew=0.8, ls="none", label=label, zorder=4)
    lines = [np.asarray(g.coords) for g in shapely.get_parts(f.geoms[hz & ((types == 1) | (types == 5))])]
    if lines:
        ax.add_collection(LineCollection(lines, colors="#404040", linewidths=1.0, zorder=3,
                                         label="shoreline construction, bridge, cable (a hazard for her)"))
    areas = [_patch(g, facecolor="#c00080", alpha=0.35, edgecolor="#c00080", lw=0.5)
             for g in f.geoms[hz & np.isin(types, (3, 6))]]
    if areas:
        ax.add_collection(PatchCollection(areas, match_original=True, zorder=3))
    if route_deg:
        lat, lon = zip(*route_deg)
        ax.plot(lon, lat, "-o", color="tab:red", lw=1.5, ms=4, label="route", zorder=5)
    if points_deg:
        lat, lon = zip(*points_deg)
        ax.plot(lon, lat, "o", color="tab:red", ms=5, mec="k", ls="none", label="queried points", zorder=6)
    for label, pts in (tracks_deg or {}).items():
        if pts:
            lat, lon = zip(*pts)
            ax.plot(lon, lat, "-", lw=1.3, label=label, zorder=5)
    ax.set_xlim(w, e)
    ax.set_ylim(s, n)
    ax.set_aspect(aspect)
    ax.set_xlabel("longitude [deg]")
    ax.set_ylabel("latitude [deg]")
    from matplotlib.patches import Patch

    handles, labels = ax.get_legend_handles_labels()
    handles += [Patch(color=LAND_RGB, label="land"),
                Patch(color=SHALLOW_RGB, label=f"shallower than {safety:g} m (draft + clearance)"),
                Patch(color=MEDIUM_RGB, label=f"{safety:g}-{2 * safety:g} m"),
                Patch(facecolor=DEEP_RGB, edgecolor="0.6", label=f"deeper than {2 * safety:g} m")]
    ax.legend(handles=handles, loc="upper left", fontsize=7, framealpha=0.9)
    ax.set_title(title or f"{f.cells.describe()} -- NOT FOR NAVIGATION", fontsize=9)
    return save_png(fig, out_png)
