"""maritime-schema traffic situations (DNV trafficgen's output) as scenarios:
``usv-guidance evaluate trafficgen DIR``.

A situation file (maritime-schema 0.2 JSON) gives the own ship and 1-3 target ships, each as
waypoints (latitude, longitude) with a leg speed in knots, and their static data (length,
width). Each becomes one scenario:

* the local frame is centred on the own ship's first waypoint (``geo.LocalFrame``, pyproj);
* the own ship sails her waypoints in order at her first leg's speed, guided; the targets
  are ``straight`` ships that steer for their own waypoints (ignoring everyone, as the
  situations intend: each is on a collision course) and sail on along their last leg past
  its end (``sail_on``: the file describes 30 minutes of their voyage, the run lasts longer);
* the scale table (``eval.scales``) gives the safe and collision distances, the own hull's
  turn rate and acceleration, the cell and the step. At ``ship`` scale the situation is
  sailed as written; at ``usv`` or ``model`` every distance is multiplied by (the scale's
  "NM" / 1852 m) and every speed by (its own speed / the ship scale's), so the geometry and
  the order of events stay the same;
* the run lasts ``PASSAGE_FACTOR`` (1.5) x the own ship's straight passage time, plus the time
  a target lies within the safe distance of her goal after she could first be there (the
  random suite's ``goal_held_s``: she may not lawfully arrive while a ship sails over her
  goal, and waiting for it is not lateness): one that has not arrived by then counts as not
  arrived (the issue's "arrives within 1.5 x the passage");
* the own ship's waters (the grid) are her route's box widened by ``WATERS_NM`` (3 NM) each
  side, in open water; targets may sail beyond it.

A file that is not such a situation is refused naming the file and the field
(``traffic_situation_07.json: targetShips[1].waypoints[0].position.lat: is required``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from usv_guidance.errors import ScenarioError
from usv_guidance.eval.random_suite import goal_held_s
from usv_guidance.eval.scales import SCALES, Scale
from usv_guidance.geo import LocalFrame
from usv_guidance.geometry import bearing_deg
from usv_guidance.planners.straight import goal_beyond_m
from usv_guidance.units import KNOT_MPS, NM_M

PASSAGE_FACTOR = 1.5
WATERS_NM = 3.0


def _get(obj, path: list, source: str):
    where = ""
    for key in path:
        where += f"[{key}]" if isinstance(key, int) else (f".{key}" if where else key)
        ok = (isinstance(obj, list) and isinstance(key, int) and -len(obj) <= key < len(obj)) or (
            isinstance(obj, dict) and key in obj)
        if not ok:
            raise ScenarioError("is required", source=source, field=where)
        obj = obj[key]
    return obj, where


def _number(obj, path: list, source: str, *, positive: bool = False) -> float:
    value, where = _get(obj, path, source)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ScenarioError(f"must be a number, not {value!r}", source=source, field=where)
    if positive and value <= 0:
        raise ScenarioError(f"must be positive, not {value!r}", source=source, field=where)
    return float(value)


def _ship(data: dict, key: list, source: str, frame: LocalFrame | None):
    """(frame, points in the local frame (m), leg speed (m/s), length, width, mmsi, name) of one ship."""
    wps, where = _get(data, key + ["waypoints"], source)
    if not isinstance(wps, list) or len(wps) < 2:
        raise ScenarioError("must list at least two waypoints", source=source, field=where)
    geo = []
    for k in range(len(wps)):
        lat = _number(data, key + ["waypoints", k, "position", "lat"], source)
        lon = _number(data, key + ["waypoints", k, "position", "lon"], source)
        if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
            raise ScenarioError(f"({lat}, {lon}) is not a latitude and longitude", source=source,
                                field=f"{where}[{k}].position")
        geo.append((lat, lon))
    if frame is None:
        frame = LocalFrame(*geo[0])
    points = [frame.geodetic2enu(lat, lon) for lat, lon in geo]
    sog_kn = _number(data, key + ["waypoints", 0, "leg", "sog"], source, positive=True)
    static, _ = _get(data, key + ["static"], source)
    static = static if isinstance(static, dict) else {}          # static data is optional: what is there and sound
    dims = static.get("dimensions") if isinstance(static.get("dimensions"), dict) else {}
    mmsi = static.get("mmsi")
    name = static.get("name")
    return (frame, points, sog_kn * KNOT_MPS, _size_m(dims.get("length")), _size_m(dims.get("width")),
            mmsi if isinstance(mmsi, int) and not isinstance(mmsi, bool) else None,
            name if isinstance(name, str) else None)


def _size_m(value) -> float | None:
    """A hull dimension when the file gives a positive finite number, else unknown."""
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value) and value > 0
    return float(value) if ok else None


def sail_on(route: list, speed_mps: float, run_s: float, nm_m: float) -> dict:
    """A target's route as the scenario's ``waypoints_m`` and ``goal_m``: she steers for each of
    its points in turn and, past the last, sails on along her last leg for the rest of the run
    (a goal far beyond it: ``planners.straight.goal_beyond_m``).

    A situation's route is the part of her voyage it describes (trafficgen: one straight
    30-minute leg), not a passage that ends there: a ship on passage does not stop dead in the
    sea because the file's route ends, and the run lasts longer than the leg (1.5 x the own
    ship's passage). Stopped where her leg ended, a target lay on the own ship's track or at
    her goal for the rest of the run (usv situation 40: 10 m from her goal), a vessel that is
    not there. She keeps her route as waypoints, so that she stays a scripted ship: ``--sea``
    adds no manoeuvre of its own to a ship that follows her file (``sea_suite.with_sea``)."""
    (e0, n0), (e1, n1) = route[-2], route[-1]
    if math.hypot(e1 - e0, n1 - n0) <= 0.0:   # a last leg of no length: no course to sail on; she stops there (``legs``)
        return {"waypoints_m": route[1:-1], "goal_m": route[-1]}
    heading = float(bearing_deg(e1 - e0, n1 - n0))
    return {"waypoints_m": route[1:], "goal_m": goal_beyond_m(route[-1], heading, speed_mps, run_s, nm_m)}


def legs(route: list, speed_mps: float) -> list[dict]:
    """A target's route as ``goal_held_s``'s straight lines: one per leg, each sailed only while
    she is on it (``between_s``), the last for ever (``sail_on``) -- or, a last leg of no length,
    lying where it ends, as ``sail_on`` stops her there."""
    out, t = [], 0.0
    for k, (a, b) in enumerate(zip(route, route[1:])):
        leg_m = math.dist(a, b)
        if leg_m <= 0.0:
            if k == len(route) - 2:
                out.append({"start_m": list(b), "heading_deg": 0.0, "speed_mps": 0.0, "between_s": (t, math.inf)})
            continue
        heading = float(bearing_deg(b[0] - a[0], b[1] - a[1]))
        rad = math.radians(heading)
        end = math.inf if k == len(route) - 2 else t + leg_m / speed_mps
        out.append({"start_m": [a[0] - speed_mps * t * math.sin(rad), a[1] - speed_mps * t * math.cos(rad)],
                    "heading_deg": heading, "speed_mps": speed_mps, "between_s": (t, end)})
        t += leg_m / speed_mps
    return out


def situation_scenario(path: Path, scale: Scale = SCALES["ship"], planner: str = "lsda-apf") -> dict:
    """One maritime-schema situation file as a scenario dict (``scenario.parse_scenario``'s input)."""
    source = str(path)
    try:
        data = json.loads(Path(path).read_text())
    except OSError as exc:
        raise ScenarioError(f"cannot be read: {exc.strerror or exc}", source=source) from exc
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"is not JSON: {exc}", source=source) from exc
    if not isinstance(data, dict):
        raise ScenarioError("must be a JSON object (a maritime-schema traffic situation)", source=source)
    k_d = scale.nm_m / NM_M
    k_v = scale.own_speed_mps / SCALES["ship"].own_speed_mps
    frame, own_pts, own_v, own_len, own_w, own_mmsi, own_name = _ship(data, ["ownShip"], source, None)
    targets, tlist = [], data.get("targetShips", [])
    if not isinstance(tlist, list) or not tlist:
        raise ScenarioError("must list at least one target ship", source=source, field="targetShips")
    for k in range(len(tlist)):
        targets.append(_ship(data, ["targetShips", k], source, frame)[1:])

    def scaled(p):
        return [p[0] * k_d, p[1] * k_d]

    def dim(x):
        return None if x is None else x * k_d

    own_route = [scaled(p) for p in own_pts]
    v = own_v * k_v
    heading = float(bearing_deg(own_route[1][0] - own_route[0][0], own_route[1][1] - own_route[0][1]))
    own = {"name": own_name or "OWN", "start_m": own_route[0], "goal_m": own_route[-1], "speed_mps": v,
           "heading_deg": heading, "guidance": planner, "max_turn_rate_deg_s": scale.max_turn_rate_deg_s,
           "max_accel_mps2": scale.max_accel_mps2}
    if len(own_route) > 2:
        own["waypoints_m"] = own_route[1:-1]
    for key, value in (("length_m", dim(own_len)), ("beam_m", dim(own_w)), ("mmsi", own_mmsi)):
        if value is not None:
            own[key] = value
    passage_s = sum(math.dist(a, b) for a, b in zip(own_route, own_route[1:])) / v
    safe_m = scale.safe_distance_nm * scale.nm_m
    routes = [[scaled(q) for q in pts] for pts, *_ in targets]
    lines = [line for route, (_, sog, *_) in zip(routes, targets) for line in legs(route, sog * k_v)]
    run_s = PASSAGE_FACTOR * passage_s
    for _ in range(2):   # the holding over the run, and once more over the run that results
        run_s = PASSAGE_FACTOR * passage_s + goal_held_s(own["goal_m"], lines, safe_m, passage_s, run_s)
    run_s += scale.dt_s
    vessels = [own]
    names = {own["name"]}
    for k, (route, (_, sog, length, width, mmsi, name)) in enumerate(zip(routes, targets), start=1):
        label = name if name and name not in names else f"T{k}"
        names.add(label)
        ship = {"name": label, "start_m": route[0], "speed_mps": sog * k_v, "guidance": "straight",
                "heading_deg": float(bearing_deg(route[1][0] - route[0][0], route[1][1] - route[0][1])),
                **sail_on(route, sog * k_v, run_s, scale.nm_m),
                "max_turn_rate_deg_s": scale.max_turn_rate_deg_s, "max_accel_mps2": scale.max_accel_mps2}
        for key, value in (("length_m", dim(length)), ("beam_m", dim(width)), ("mmsi", mmsi)):
            if value is not None:
                ship[key] = value
        vessels.append(ship)
    xs, ys = [p[0] for p in own_route], [p[1] for p in own_route]
    pad = WATERS_NM * scale.nm_m
    cell = scale.cell_size_m
    lo = (math.floor((min(xs) - pad) / cell) * cell, math.floor((min(ys) - pad) / cell) * cell)
    width_cells = int(math.ceil((max(xs) + pad - lo[0]) / cell))
    height_cells = int(math.ceil((max(ys) + pad - lo[1]) / cell))
    title = data.get("title") if isinstance(data.get("title"), str) else ""
    return {"name": Path(path).stem, "description": f"trafficgen {title} ({scale.name} scale)".replace("  ", " "),
            "dt_s": scale.dt_s, "max_time_s": run_s,
            "safe_distance_m": safe_m,
            "collision_distance_m": scale.collision_distance_nm * scale.nm_m,
            "grid": {"cell_size_m": cell, "width": width_cells, "height": height_cells, "origin_m": list(lo),
                     # the chart's latitude and longitude hold only for the situation as written
                     **({"geo_origin": [frame.lat0_deg, frame.lon0_deg]} if k_d == 1.0 else {})},
            "vessel": vessels}


def trafficgen_scenarios(folder: Path, scale: Scale = SCALES["ship"], planner: str = "lsda-apf") -> list[dict]:
    """Every ``*.json`` situation of ``folder``, in name order."""
    files = sorted(Path(folder).glob("*.json"))
    if not files:
        raise ScenarioError("holds no traffic situation files (*.json)", source=str(folder))
    return [situation_scenario(f, scale, planner) for f in files]
