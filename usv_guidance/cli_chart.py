"""The chart side of the command line: the flags that say what a chart is read for (her
draft, under-keel clearance, air draft) on every subcommand that sails or checks a route, and
``usv-guidance chart`` (what a cell says at given points, and its plot)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from usv_guidance.errors import UsvGuidanceError


def _vessel_depth_flags(p: argparse.ArgumentParser, *, draft_required: bool) -> None:
    """What a chart is read for: her draft, under-keel clearance and air draft."""
    p.add_argument("--draft-m", type=float, required=draft_required,
                   help="her draft: keel below the waterline, metres" + ("" if draft_required else
                                                                        " (required with --chart)"))
    p.add_argument("--ukc-m", type=float, default=0.5, help="under-keel clearance kept (default 0.5 m)")
    p.add_argument("--air-draft-m", type=float, help="mast top above the waterline: lower bridges and cables are "
                                                     "hazards (default: overhead clearances are not judged)")


def _chart_flags(p: argparse.ArgumentParser) -> None:
    """--chart and the vessel's depths, the same on every subcommand that sails or checks a route."""
    p.add_argument("--chart", nargs="+", type=Path, default=[], metavar="CELL.000",
                   help="S-57 chart cells (updates .001, ... beside them are applied): land, shoal water for "
                        "--draft-m and hazards become rocks for the planner")
    _vessel_depth_flags(p, draft_required=False)
    p.add_argument("--chart-margin-m", type=float, help="water kept from charted dangers (default: her turning "
                                                        "radius at cruise speed, at least one grid cell)")


def chart_features_of(args: argparse.Namespace):
    """The chart's features for the vessel the flags describe, or None without --chart."""
    if not args.chart:
        return None
    from usv_guidance.charts import ChartVessel, read_chart

    if args.draft_m is None:
        raise UsvGuidanceError("--chart needs --draft-m (her draft in metres)", field="--draft-m")
    if args.chart_margin_m is not None and not args.chart_margin_m >= 0:
        raise UsvGuidanceError(f"must be 0 or more metres, not {args.chart_margin_m:g}", field="--chart-margin-m")
    return read_chart(args.chart, ChartVessel(args.draft_m, args.ukc_m, args.air_draft_m))


def _lat_lon(text: str, where: str) -> tuple[float, float]:
    """A 'lat,lon' pair in decimal degrees, or one line saying what is wrong with it."""
    import math

    parts = [p.strip() for p in text.split(",")]
    try:
        lat, lon = (float(p) for p in parts)
    except ValueError:
        raise UsvGuidanceError(f"{text.strip()!r} is not LAT,LON in decimal degrees", source=where) from None
    if not (math.isfinite(lat) and math.isfinite(lon) and -90 <= lat <= 90 and -180 <= lon <= 180):
        raise UsvGuidanceError(f"{text.strip()!r}: latitude must be in [-90, 90] and longitude in [-180, 180]",
                               source=where)
    return lat, lon


def _hemi(deg: float, letters: str) -> str:
    """38.9712 N, 76.4503 W: degrees as a seaman reads them."""
    return f"{abs(deg):.4f} {letters[0] if deg >= 0 else letters[1]}"


def cmd_chart(args: argparse.Namespace) -> int:
    from collections import Counter

    from usv_guidance.charts import ChartVessel, chart_store

    points = [_lat_lon(q, "--query") for q in args.query]
    if args.query_file is not None:
        try:
            text = args.query_file.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise UsvGuidanceError("file not found", source=str(args.query_file)) from None
        except (OSError, UnicodeDecodeError) as exc:
            raise UsvGuidanceError(f"cannot read: {exc}", source=str(args.query_file)) from None
        for k, line in enumerate(text.splitlines(), start=1):
            if line.strip() and not line.lstrip().startswith("#"):
                points.append(_lat_lon(line, f"{args.query_file}: line {k}"))
    bbox = None
    if args.bbox is not None:
        try:
            bbox = tuple(float(v) for v in args.bbox.split(","))
        except ValueError:
            bbox = ()
        if len(bbox) != 4 or not (bbox[0] < bbox[2] and bbox[1] < bbox[3]):
            raise UsvGuidanceError(f"{args.bbox!r} is not S,W,N,E with S < N and W < E", source="--bbox")
    store = chart_store(args.cells, ChartVessel(args.draft_m, args.ukc_m, args.air_draft_m))
    f = store.features
    if points:
        lat, lon = zip(*points)
        for (la, lo), c in zip(points, store.classify_deg(lat, lon)):
            print(f"{la:.6f},{lo:.6f} {c.klass} {c.detail}")
    else:
        counts = Counter(f.klass)
        print(f"chart {f.cells.describe()}: NOT FOR NAVIGATION")
        print(f"  read for draft {args.draft_m:g} m + clearance {args.ukc_m:g} m = safety depth "
              f"{f.vessel.safety_depth_m:g} m; " + (f"air draft {args.air_draft_m:g} m" if args.air_draft_m
                                                     is not None else "no air draft: bridges and cables not judged"))
        print("  features: " + ", ".join(f"{counts[k]} {k}" for k in ("land", "shallow", "hazard", "water")))
        w, s, e, n = store.bounds_m()
        (s_lat, w_lon), (n_lat, e_lon) = store.frame.enu2geodetic(w, s), store.frame.enu2geodetic(e, n)
        print(f"  extent: {_hemi(s_lat, 'NS')} to {_hemi(n_lat, 'NS')}, {_hemi(w_lon, 'EW')} to {_hemi(e_lon, 'EW')} "
              f"({(e - w) / 1000:.1f} x {(n - s) / 1000:.1f} km)")
    if args.plot:
        from usv_guidance.charts.plot import plot_chart

        out = plot_chart(f, args.plot, bbox_deg=bbox, points_deg=points or None)
        print(f"wrote {out}", file=sys.stderr if points else sys.stdout)
    return 0
