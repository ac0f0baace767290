"""What ``usv-guidance mission`` says about a mission file: a summary for people, JSON for machines."""

from __future__ import annotations

import math

from usv_guidance.mission.chart import Chart
from usv_guidance.mission.global_path import GlobalPath
from usv_guidance.mission.model import Mission
from usv_guidance.wording import counted


def mission_json(m: Mission, route_warnings: list[str], chart: Chart | None, path: GlobalPath | None,
                 default_speed_mps: float) -> dict:
    route, _ = m.route(default_speed_mps)
    f = m.fences
    legs = []
    prev = (0.0, 0.0)
    for k, rp in enumerate(route):
        here = chart.route_m[k] if chart else None
        dist = math.hypot(here[0] - prev[0], here[1] - prev[1]) if here else None
        legs.append({"lat": rp.lat_deg, "lon": rp.lon_deg, "speed_mps": rp.speed_mps, "label": rp.label,
                     "acceptance_m": rp.acceptance_m, "hold_s": None if rp.hold_s is None else (
                         "until told" if math.isinf(rp.hold_s) else rp.hold_s),
                     "distance_m": dist})
        prev = here or prev
    straight = sum(leg["distance_m"] or 0.0 for leg in legs)
    length = path.length_m if path else straight
    time_s = 0.0
    if path:
        for leg_pts, k in zip(path.legs_m, range(len(route))):
            from usv_guidance.sim.metrics import path_length_m

            time_s += path_length_m(leg_pts) / route[k].speed_mps
    else:
        time_s = sum((leg["distance_m"] or 0.0) / leg["speed_mps"] for leg in legs)
    time_s += sum(rp.hold_s for rp in route if rp.hold_s and not math.isinf(rp.hold_s))
    return {
        "source": m.source,
        "home": {"lat": m.home[0], "lon": m.home[1]} if m.home else None,
        "cruise_speed_mps": m.cruise_speed_mps,
        "waypoints": legs,
        "fences": {
            "inclusion_polygons": [[list(p) for p in poly] for poly in f.inclusion_polygons],
            "exclusion_polygons": [[list(p) for p in poly] for poly in f.exclusion_polygons],
            "inclusion_circles": [{"lat": c.lat_deg, "lon": c.lon_deg, "radius_m": c.radius_m}
                                  for c in f.inclusion_circles],
            "exclusion_circles": [{"lat": c.lat_deg, "lon": c.lon_deg, "radius_m": c.radius_m}
                                  for c in f.exclusion_circles],
        },
        "rally_points": [list(p) for p in m.rally],
        "warnings": m.warnings + route_warnings,
        "straight_length_m": straight,
        "path_length_m": length,
        "estimated_time_s": time_s,
        "global_path_m": [list(p) for p in path.points_m] if path else None,
        "grid": {"cell_size_m": chart.grid.cell_size_m, "width": chart.grid.width, "height": chart.grid.height,
                 "margin_m": chart.margin_m} if chart else None,
    }


def mission_text(d: dict) -> str:
    lines = [f"mission {d['source']}"]
    home = d["home"]
    lines.append(f"  home: {home['lat']:.7f}, {home['lon']:.7f}" if home else "  home: none in the file")
    lines.append(f"  {counted(len(d['waypoints']), 'waypoint')}:")
    for k, w in enumerate(d["waypoints"], start=1):
        dist = f"{w['distance_m']:8.0f} m" if w["distance_m"] is not None else "        "
        hold = f"  hold {w['hold_s']}" + (" s" if isinstance(w["hold_s"], float) else "") if w["hold_s"] else ""
        lines.append(f"   {k:3d}. {w['lat']:.7f}, {w['lon']:.7f}  {dist}  {w['speed_mps']:.1f} m/s  "
                     f"{w['label']}{hold}")
    f = d["fences"]
    lines.append(f"  fences: {len(f['inclusion_polygons'])} inclusion and {len(f['exclusion_polygons'])} exclusion "
                 f"polygons, {len(f['inclusion_circles'])} inclusion and {len(f['exclusion_circles'])} exclusion circles")
    if d["rally_points"]:
        lines.append(f"  rally points: {len(d['rally_points'])}")
    lines.append(f"  length: {d['straight_length_m']:.0f} m waypoint to waypoint, {d['path_length_m']:.0f} m "
                 f"along the global path; about {d['estimated_time_s'] / 60:.1f} min")
    for w in d["warnings"]:
        lines.append(f"  warning: {w}")
    return "\n".join(lines)
