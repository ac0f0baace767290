#!/usr/bin/env python3
"""Write a scenario's guided boat as a QGroundControl .plan: its route as waypoints, the
scenario's rocks as exclusion fences (occupied cells as squares, circles and polygons
as they are), geo-referenced at ``grid.geo_origin`` or ``--geo-origin LAT LON``.

    python tools/scenario_to_plan.py SCENARIO.toml OUT.plan [--vessel NAME] [--geo-origin LAT LON]
"""

from __future__ import annotations

import argparse
import math
import sys

from usv_guidance.errors import UsvGuidanceError
from usv_guidance.geo import LocalFrame
from usv_guidance.mission import Circle, Fences, Item, Mission, save_plan
from usv_guidance.mission import commands as C
from usv_guidance.scenario import load_scenario


def scenario_plan(path, vessel: str | None = None, geo_origin=None) -> Mission:
    scn = load_scenario(path)
    origin = geo_origin or scn.grid.geo_origin
    if origin is None:
        raise UsvGuidanceError("needs grid.geo_origin or --geo-origin", source=str(path))
    frame = LocalFrame(*origin)
    guided = [v for v in scn.vessels if v.guided and (vessel is None or v.name == vessel)]
    if not guided:
        raise UsvGuidanceError(f"no guided vessel {vessel or ''}".strip(), source=str(path))
    boat = next((v for v in guided if v.guidance == "mavlink"), guided[0])
    home = (*frame.enu2geodetic(*boat.start_m), 0.0)
    items = [Item(C.DO_CHANGE_SPEED, 2, (1.0, boat.speed_mps, -1.0, 0.0), math.nan, math.nan, math.nan, True, 1)]
    for k, (e, n) in enumerate(boat.route_m, start=2):
        lat, lon = frame.enu2geodetic(e, n)
        items.append(Item(C.NAV_WAYPOINT, 3, (0.0, 0.0, 0.0, math.nan), lat, lon, 0.0, True, k))
    g = scn.grid
    c = g.cell_size_m
    squares = []
    for ix, iy in g.obstacles:
        e0, n0 = g.origin_m[0] + ix * c, g.origin_m[1] + iy * c
        squares.append(tuple(frame.enu2geodetic(e, n) for e, n in ((e0, n0), (e0 + c, n0), (e0 + c, n0 + c), (e0, n0 + c))))
    polys = [tuple(frame.enu2geodetic(e, n) for e, n in poly) for poly in g.obstacle_polygons]
    circles = [Circle(*frame.enu2geodetic(e, n), r) for e, n, r in g.obstacle_circles]
    return Mission(str(path), home, items, boat.speed_mps, Fences((), tuple(squares + polys), (), tuple(circles)))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("out")
    ap.add_argument("--vessel", help="which guided vessel (default: the mavlink one, else the first)")
    ap.add_argument("--geo-origin", type=float, nargs=2, metavar=("LAT", "LON"))
    args = ap.parse_args(argv)
    try:
        m = scenario_plan(args.scenario, args.vessel, tuple(args.geo_origin) if args.geo_origin else None)
    except UsvGuidanceError as exc:
        print(f"scenario_to_plan: error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {save_plan(m, args.out)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
