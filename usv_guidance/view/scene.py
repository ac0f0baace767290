"""One control step as messages a viewer can draw (pure: no sockets, no clocks, no foxglove).

The topics, the same from the daemon, the simulator and the demo (``TOPICS``):

=================  ==================  ==========================================================
topic              schema              what
=================  ==================  ==========================================================
``/own/fix``       foxglove.LocationFix  the own ship: lat, lon, heading, velocity
``/own/pose``      foxglove.PoseInFrame  the same in the local frame (``local``: x east, y north)
``/tracks``        JSON                every target: id, MMSI, sources, position, course, speed,
                                       room kept, its position's covariance ellipse (one sigma),
                                       age of its last report
``/tracks/map``    foxglove.GeoJSON      the targets, their 2-sigma ellipses and their room, for the Map panel
``/encounters``    JSON                each open encounter: class, the own role and action, the
                                       COLREGS rule, range, CPA, TCPA
``/decision``      JSON                mode, the command, the rule that decided and why, the
                                       predicted CPA, the chosen candidate's cost terms and every
                                       candidate's heading, speed and total cost
``/mission``       foxglove.GeoJSON      the legs and waypoints
``/chart``         foxglove.GeoJSON      what the planner keeps off: the grid's rocks, land and fences
``/truth``         foxglove.GeoJSON      the simulator's vessels as they really are (simulation only)
``/log``           foxglove.Log          what the daemon says (its STATUSTEXTs) and the encounters
=================  ==================  ==========================================================
"""

from __future__ import annotations

import json
import math

import numpy as np

TOPICS = ("/own/fix", "/own/pose", "/tracks", "/tracks/map", "/encounters", "/decision", "/mission", "/chart",
          "/truth", "/log")
CIRCLE_POINTS = 24       # a room or an uncertainty drawn as a polygon of this many corners


def _finite(x: float) -> float | None:
    return round(float(x), 3) if x is not None and math.isfinite(x) else None


def _circle(frame, east_m: float, north_m: float, radius_m: float) -> list[list[float]]:
    a = np.linspace(0.0, 2.0 * math.pi, CIRCLE_POINTS + 1)
    lat, lon = frame.enu2geodetic(east_m + radius_m * np.sin(a), north_m + radius_m * np.cos(a))
    return [[float(x), float(y)] for x, y in zip(np.atleast_1d(lon), np.atleast_1d(lat))]


def _feature(geometry: dict, **properties) -> dict:
    return {"type": "Feature", "geometry": geometry, "properties": properties}


def _collection(features: list[dict]) -> str:
    return json.dumps({"type": "FeatureCollection", "features": features})


def tracks_payload(frame, traffic, t_s: float, sources_of=None, ellipse_of=None) -> dict:
    """``/tracks``: every target of ``traffic`` (a ``Traffic``) at ``t_s``; ``sources_of(id)`` and
    ``ellipse_of(id)`` (her position's one-sigma ellipse: semi-major m, semi-minor m, the major
    axis's direction, deg from north) where the picture knows them. ``sigma_m`` is the semi-major."""
    out = []
    if len(traffic):
        lat, lon = frame.enu2geodetic(traffic.east_m, traffic.north_m)
        lat, lon = np.atleast_1d(lat), np.atleast_1d(lon)
    for i, tid in enumerate(traffic.ids):
        fixed = traffic.fixed_s[i] if traffic.fixed_s is not None else math.inf
        ell = ellipse_of(tid) if ellipse_of else None
        out.append({"id": tid, "mmsi": traffic.mmsi[i], "sources": list(sources_of(tid)) if sources_of else ["truth"],
                    "lat": float(lat[i]), "lon": float(lon[i]), "east_m": _finite(traffic.east_m[i]),
                    "north_m": _finite(traffic.north_m[i]), "cog_deg": _finite(traffic.cog_deg[i]),
                    "sog_mps": _finite(traffic.sog_mps[i]), "room_m": _finite(traffic.radius_m[i]),
                    "sigma_m": _finite(ell[0]) if ell else None,
                    "ellipse": {"semi_major_m": _finite(ell[0]), "semi_minor_m": _finite(ell[1]),
                                "orientation_deg": _finite(ell[2])} if ell else None,
                    "age_s": _finite(t_s - fixed) if math.isfinite(fixed) else None})
    return {"t_s": t_s, "tracks": out}


def _ellipse(frame, east_m: float, north_m: float, ell: dict, sigmas: float) -> list[list[float]]:
    a = np.linspace(0.0, 2.0 * math.pi, CIRCLE_POINTS + 1)
    major, minor = sigmas * ell["semi_major_m"], sigmas * ell["semi_minor_m"]
    th = math.radians(ell["orientation_deg"])      # the major axis, from north clockwise
    u, v = major * np.cos(a), minor * np.sin(a)
    e = east_m + u * math.sin(th) + v * math.cos(th)
    n = north_m + u * math.cos(th) - v * math.sin(th)
    lat, lon = frame.enu2geodetic(e, n)
    return [[float(x), float(y)] for x, y in zip(lon, lat)]


def tracks_geojson(frame, payload: dict, safe_distance_m: float) -> str:
    """``/tracks/map``: each target a point, her position's two-sigma ellipse (about 86 % of
    where she may be), and a circle of the room the planner keeps from her (the safe distance
    plus her hull and uncertainty)."""
    features = []
    for tr in payload["tracks"]:
        if tr.get("ellipse") and tr["east_m"] is not None and tr["north_m"] is not None:
            features.append(_feature({"type": "Polygon", "coordinates": [_ellipse(frame, tr["east_m"], tr["north_m"],
                                                                                  tr["ellipse"], 2.0)]},
                                     name=f"{tr['id']} 2 sigma"))
        features.append(_feature({"type": "Point", "coordinates": [tr["lon"], tr["lat"]]}, name=tr["id"],
                                 sources="+".join(tr["sources"]), cog_deg=tr["cog_deg"], sog_mps=tr["sog_mps"]))
        room = safe_distance_m + (tr["room_m"] or 0.0)
        if tr["east_m"] is not None and tr["north_m"] is not None:
            features.append(_feature({"type": "Polygon", "coordinates": [_circle(frame, tr["east_m"], tr["north_m"],
                                                                                 room)]},
                                     name=f"{tr['id']} room", room_m=round(room, 1)))
    return _collection(features)


def encounters_payload(book, t_s: float) -> dict:
    """``/encounters``: the planner's open encounters (``encounters.EncounterBook.open``)."""
    out = []
    for enc in (book.open.values() if book is not None else ()):
        out.append({"other": enc.other, "class": str(enc.type), "action": str(enc.action),
                    "stand_on": bool(enc.stand_on), "since_s": _finite(enc.t_start_s), "range_m": _finite(enc.range_m),
                    "cpa_m": _finite(enc.cpa_m), "tcpa_s": _finite(enc.tcpa_s)})
    return {"t_s": t_s, "encounters": out}


def decision_payload(sp, decision, t_s: float) -> dict:
    """``/decision``: the setpoint and, when an encounter decided it (``local`` mode), the
    arbiter's ``Decision``: the rule, the chosen candidate's cost terms and every candidate."""
    out = {"t_s": t_s, "mode": sp.mode, "heading_deg": _finite(sp.heading_deg), "speed_mps": _finite(sp.speed_mps),
           "rule": sp.rule, "rule_target": sp.rule_target, "reason": sp.reason,
           "predicted_cpa_m": _finite(sp.predicted_cpa_m), "waypoint_index": sp.waypoint_index,
           "terms": {}, "candidates": []}
    if sp.mode == "local" and decision is not None:
        out["terms"] = {k: _finite(v) for k, v in decision.terms.items()}
        if decision.candidates:
            headings, speeds, total = decision.candidates
            out["candidates"] = [{"heading_deg": _finite(h), "speed_mps": _finite(v), "total": _finite(c)}
                                 for h, v, c in zip(np.asarray(headings).tolist(), np.asarray(speeds).tolist(),
                                                    np.asarray(total).tolist())]
    return out


def mission_geojson(frame, start_m, waypoints_m) -> str:
    """``/mission``: the legs from ``start_m`` through ``waypoints_m``, and each waypoint."""
    pts = [tuple(start_m)] + [tuple(w) for w in waypoints_m]
    e = np.array([p[0] for p in pts], dtype=float)
    n = np.array([p[1] for p in pts], dtype=float)
    lat, lon = frame.enu2geodetic(e, n)
    coords = [[float(x), float(y)] for x, y in zip(np.atleast_1d(lon), np.atleast_1d(lat))]
    features = [_feature({"type": "LineString", "coordinates": coords}, name="legs")]
    for k, c in enumerate(coords[1:], start=1):
        features.append(_feature({"type": "Point", "coordinates": c}, name=f"waypoint {k}"))
    return _collection(features)


def chart_geojson(frame, grid, max_boxes: int = 20000) -> str:
    """``/chart``: the planner's grid of what she keeps off (rocks, land, fences, their margins),
    as polygons: each row's runs of occupied cells, one box per run, from the south (at most
    ``max_boxes``: a viewer's picture, not the planner's)."""
    occ = np.asarray(grid.occupied, dtype=bool) if hasattr(grid, "occupied") else None
    if occ is None:
        return _collection([])
    cell = grid.cell_size_m
    x0, y0 = grid.origin_m
    polys = []
    for row in range(occ.shape[1]):          # occupied[ix, iy]: a row is one iy, its runs along east
        line = occ[:, row]
        if not line.any():
            continue
        edges = np.flatnonzero(np.diff(np.concatenate(([0], line.astype(np.int8), [0]))))
        for a, b in zip(edges[0::2], edges[1::2]):
            e = np.array([x0 + a * cell, x0 + b * cell, x0 + b * cell, x0 + a * cell, x0 + a * cell])
            n = np.array([y0 + row * cell, y0 + row * cell, y0 + (row + 1) * cell, y0 + (row + 1) * cell,
                          y0 + row * cell])
            lat, lon = frame.enu2geodetic(e, n)
            polys.append([[float(x), float(y)] for x, y in zip(lon, lat)])
            if len(polys) >= max_boxes:
                break
        if len(polys) >= max_boxes:
            break
    return _collection([_feature({"type": "MultiPolygon", "coordinates": [[p] for p in polys]}, name="kept off")])


def truth_geojson(frame, traffic) -> str:
    """``/truth``: the simulated vessels where they really are."""
    features = []
    if len(traffic):
        lat, lon = frame.enu2geodetic(traffic.east_m, traffic.north_m)
        for i, tid in enumerate(traffic.ids):
            features.append(_feature({"type": "Point", "coordinates": [float(np.atleast_1d(lon)[i]),
                                                                       float(np.atleast_1d(lat)[i])]},
                                     name=f"{tid} (true)", cog_deg=_finite(traffic.cog_deg[i]),
                                     sog_mps=_finite(traffic.sog_mps[i])))
    return _collection(features)
