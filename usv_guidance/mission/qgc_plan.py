"""QGroundControl ``.plan`` files (JSON, ``fileType: "Plan"``): reader and writer.

Read: mission version 2 (7-element ``params`` = p1..p4, lat, lon, alt) and the
legacy form (``coordinate`` + 4 params); ``plannedHomePosition``; ``cruiseSpeed``;
SimpleItems; ComplexItems with pre-computed ``Items`` (survey and other
transect styles: ``TransectStyleComplexItem.Items``); geoFence version 1
(``polygon``, an exclusion-less legacy list) and 2 (``polygons`` with
``inclusion``, ``circles``); rally points. A ComplexItem without pre-computed
items (a StructureScan, say) is refused: what the boat would sail is computed
by QGroundControl's own geometry, which is not in the file.

Written: plan version 1 with mission version 2, the form QGroundControl writes
today, for ArduPilot (firmwareType 3) surface boats (vehicleType 11).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from usv_guidance.limits import MAX_DISTANCE_M, MAX_SPEED_MPS
from usv_guidance.mission import commands as C
from usv_guidance.mission.model import read_mission_text, skipped_command_warnings, Circle, Fences, Item, Mission, MissionError

SUPPORTED_MISSION_VERSIONS = (1, 2)


def _num(value, src: str, fld: str, *, allow_null=False) -> float:
    if value is None and allow_null:
        return math.nan
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise MissionError(f"must be a number, not {value!r}", source=src, field=fld)
    return float(value)


def _list(value, src: str, fld: str, what: str) -> list:
    """``value`` when it is a list (``None``: an empty one), else a MissionError naming ``fld``."""
    if value is None:
        return []
    if not isinstance(value, list):
        raise MissionError(f"must be a list of {what}, not {value!r:.40}", source=src, field=fld)
    return value


def _point(p, src: str, fld: str) -> tuple[float, float]:
    """A ``[lat, lon]`` or ``[lat, lon, alt]`` list, checked."""
    if not isinstance(p, list) or len(p) not in (2, 3):
        raise MissionError(f"must be [latitude, longitude] or [latitude, longitude, altitude], not {p!r:.40}",
                           source=src, field=fld)
    return _latlon(p[0], p[1], src, fld)


def _latlon(lat, lon, src: str, fld: str) -> tuple[float, float]:
    lat = _num(lat, src, f"{fld} latitude")
    lon = _num(lon, src, f"{fld} longitude")
    if not (math.isfinite(lat) and -90.0 <= lat <= 90.0):
        raise MissionError(f"latitude {lat} is not in [-90, 90]", source=src, field=fld)
    if not (math.isfinite(lon) and -180.0 <= lon <= 180.0):
        raise MissionError(f"longitude {lon} is not in [-180, 180]", source=src, field=fld)
    return lat, lon


def _simple_item(raw: dict, src: str, fld: str) -> Item:
    if not isinstance(raw, dict):
        raise MissionError("must be an object", source=src, field=fld)
    command = raw.get("command")
    if isinstance(command, bool) or not isinstance(command, int):
        raise MissionError(f"command must be a whole number, not {command!r}", source=src, field=f"{fld}.command")
    frame = raw.get("frame", 3)
    params = raw.get("params")
    if not isinstance(params, list):
        raise MissionError("params must be a list", source=src, field=f"{fld}.params")
    if "coordinate" in raw:  # legacy: 4 params + coordinate [lat, lon, alt]
        coord = raw["coordinate"]
        if not isinstance(coord, list) or len(coord) != 3:
            raise MissionError("coordinate must be [lat, lon, alt]", source=src, field=f"{fld}.coordinate")
        if len(params) != 4:
            raise MissionError(f"a legacy item has 4 params, not {len(params)}", source=src, field=f"{fld}.params")
        p = [_num(v, src, f"{fld}.params[{k}]", allow_null=True) for k, v in enumerate(params)]
        lat_raw, lon_raw, alt_raw = coord
        fld_pos = f"{fld}.coordinate"
    else:
        if len(params) != 7:
            raise MissionError(f"must have 7 params (p1-p4, lat, lon, alt), not {len(params)}", source=src,
                               field=f"{fld}.params")
        p = [_num(v, src, f"{fld}.params[{k}]", allow_null=True) for k, v in enumerate(params[:4])]
        lat_raw, lon_raw, alt_raw = params[4:7]
        fld_pos = f"{fld}.params"
    positioned = command in C.NAV_WITH_POSITION or command in (C.RALLY_POINT,)
    if positioned:
        lat, lon = _latlon(lat_raw, lon_raw, src, fld_pos)
    else:  # a DO_ command's "position" fields are params 5 and 6 by another name: keep them as numbers
        lat = _num(lat_raw, src, f"{fld_pos} (param 5)", allow_null=True)
        lon = _num(lon_raw, src, f"{fld_pos} (param 6)", allow_null=True)
    alt = _num(alt_raw, src, f"{fld_pos} altitude", allow_null=True)
    for k, v in enumerate(p):
        if math.isinf(v):
            raise MissionError("must be finite", source=src, field=f"{fld}.params[{k}]")
    jump = raw.get("doJumpId")
    return Item(int(command), int(frame) if isinstance(frame, int) else 3, (p[0], p[1], p[2], p[3]), lat, lon, alt,
                bool(raw.get("autoContinue", True)), int(jump) if isinstance(jump, int) else None)


def _items(raw_items, src: str, warnings: list[str]) -> list[Item]:
    if not isinstance(raw_items, list):
        raise MissionError("is missing or not a list", source=src, field="mission.items")
    out: list[Item] = []
    for k, raw in enumerate(raw_items):
        fld = f"mission.items[{k}]"
        kind = raw.get("type") if isinstance(raw, dict) else None
        if kind == "SimpleItem":
            out.append(_simple_item(raw, src, fld))
        elif kind == "ComplexItem":
            complex_type = raw.get("complexItemType", "?")
            pre = None
            for holder in (raw.get("TransectStyleComplexItem"), raw):
                if isinstance(holder, dict) and isinstance(holder.get("Items"), list):
                    pre = holder["Items"]
                    break
            if pre is None:
                raise MissionError(f"ComplexItem {complex_type!r} has no pre-computed items: QGroundControl computes "
                                   "its path from geometry this file does not carry; save it as waypoints",
                                   source=src, field=fld)
            for j, sub in enumerate(pre):
                out.append(_simple_item(sub, src, f"{fld}.Items[{j}]"))
            warnings.append(f"{fld}: ComplexItem {complex_type!r} read as its {len(pre)} pre-computed items")
        else:
            raise MissionError(f"type must be \"SimpleItem\" or \"ComplexItem\", not {kind!r}", source=src, field=fld)
    return out


def _fences(raw, src: str) -> Fences:
    if raw is None:
        return Fences()
    if not isinstance(raw, dict):
        raise MissionError("must be an object", source=src, field="geoFence")
    incl_p, excl_p, incl_c, excl_c = [], [], [], []
    if raw.get("version", 2) == 1:  # legacy: one "polygon", an inclusion (breach) fence
        poly = _list(raw.get("polygon"), src, "geoFence.polygon", "[latitude, longitude] vertices")
        if poly:
            incl_p.append(tuple(_point(p, src, f"geoFence.polygon[{k}]") for k, p in enumerate(poly)))
        return Fences(tuple(incl_p))
    for k, poly in enumerate(_list(raw.get("polygons"), src, "geoFence.polygons", "polygon objects")):
        fld = f"geoFence.polygons[{k}]"
        pts = poly.get("polygon") if isinstance(poly, dict) else None
        if not isinstance(pts, list) or len(pts) < 3:
            raise MissionError("a fence polygon needs at least 3 vertices", source=src, field=fld)
        verts = tuple(_point(p, src, f"{fld}.polygon[{j}]") for j, p in enumerate(pts))
        (incl_p if poly.get("inclusion", True) else excl_p).append(verts)
    for k, circ in enumerate(_list(raw.get("circles"), src, "geoFence.circles", "circle objects")):
        fld = f"geoFence.circles[{k}]"
        body = circ.get("circle") if isinstance(circ, dict) else None
        if not isinstance(body, dict) or "center" not in body or "radius" not in body:
            raise MissionError("a fence circle needs circle.center and circle.radius", source=src, field=fld)
        lat, lon = _point(body["center"], src, f"{fld}.circle.center")
        radius = _num(body["radius"], src, f"{fld}.circle.radius")
        if not 0 < radius <= MAX_DISTANCE_M:
            raise MissionError(f"radius must be positive and at most {MAX_DISTANCE_M:g} m, not {radius:g}",
                               source=src, field=f"{fld}.circle.radius")
        (incl_c if circ.get("inclusion", True) else excl_c).append(Circle(lat, lon, radius))
    return Fences(tuple(incl_p), tuple(excl_p), tuple(incl_c), tuple(excl_c))


def parse_plan(text: str, source: str) -> Mission:
    if not text.strip():
        raise MissionError("the file is empty", source=source)
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise MissionError(f"not JSON: {exc.msg} at line {exc.lineno}", source=source) from exc
    except RecursionError:
        raise MissionError("arrays or objects nested too deeply to read", source=source) from None
    if not isinstance(data, dict):
        raise MissionError("not a QGroundControl plan (the JSON is not an object)", source=source)
    if data.get("fileType") != "Plan":
        raise MissionError(f"fileType must be \"Plan\", not {data.get('fileType')!r}", source=source, field="fileType")
    mission = data.get("mission")
    if not isinstance(mission, dict):
        raise MissionError("is missing", source=source, field="mission")
    version = mission.get("version")
    if version not in SUPPORTED_MISSION_VERSIONS:
        raise MissionError(f"mission version {version!r} is not supported (only 1 and 2)", source=source,
                           field="mission.version")
    warnings: list[str] = []
    items = _items(mission.get("items"), source, warnings)
    home = None
    raw_home = mission.get("plannedHomePosition")
    if isinstance(raw_home, list) and len(raw_home) == 3:
        lat, lon = _latlon(raw_home[0], raw_home[1], source, "mission.plannedHomePosition")
        alt = _num(raw_home[2], source, "mission.plannedHomePosition altitude", allow_null=True)
        home = None if lat == 0.0 and lon == 0.0 else (lat, lon, alt)
        if home is None:
            warnings.append("mission.plannedHomePosition is 0, 0: no home")
    cruise = mission.get("cruiseSpeed")
    cruise = _num(cruise, source, "mission.cruiseSpeed") if cruise is not None else None
    if cruise is not None and not 0 < cruise <= MAX_SPEED_MPS:
        raise MissionError(f"must be positive and at most {MAX_SPEED_MPS:g} m/s, not {cruise:g}", source=source,
                           field="mission.cruiseSpeed")
    rally = []
    raw_rally = data.get("rallyPoints", {})
    points = _list(raw_rally.get("points") if isinstance(raw_rally, dict) else None, source, "rallyPoints.points",
                   "[latitude, longitude, altitude] points")
    for k, p in enumerate(points):
        lat, lon = _point(p, source, f"rallyPoints.points[{k}]")
        alt = _num(p[2], source, f"rallyPoints.points[{k}] altitude", allow_null=True) if len(p) > 2 else 0.0
        rally.append((lat, lon, 0.0 if math.isnan(alt) else alt))
    warnings.extend(skipped_command_warnings(items))
    return Mission(source, home, items, cruise, _fences(data.get("geoFence"), source), rally, warnings)


def load_plan(path: str | Path) -> Mission:
    return parse_plan(read_mission_text(path), str(path))


def _nullable(v: float):
    return None if isinstance(v, float) and math.isnan(v) else v


def plan_dict(m: Mission) -> dict:
    items = []
    for k, it in enumerate(m.items):
        items.append({
            "autoContinue": it.autocontinue, "command": it.command, "doJumpId": it.jump_id or k + 1,
            "frame": it.frame, "params": [_nullable(v) for v in (*it.params, it.lat_deg, it.lon_deg, it.alt_m)],
            "type": "SimpleItem",
        })
    f = m.fences
    polygons = [{"inclusion": True, "polygon": [list(p) for p in poly], "version": 1} for poly in f.inclusion_polygons]
    polygons += [{"inclusion": False, "polygon": [list(p) for p in poly], "version": 1} for poly in f.exclusion_polygons]
    circles = [{"circle": {"center": [c.lat_deg, c.lon_deg], "radius": c.radius_m}, "inclusion": inc, "version": 1}
               for inc, group in ((True, f.inclusion_circles), (False, f.exclusion_circles)) for c in group]
    mission = {"firmwareType": 3, "globalPlanAltitudeMode": 1, "hoverSpeed": 5, "items": items,
               "plannedHomePosition": list(m.home) if m.home else [0.0, 0.0, 0.0], "vehicleType": 11, "version": 2}
    if m.cruise_speed_mps is not None:  # absent: QGroundControl uses its own default
        mission["cruiseSpeed"] = m.cruise_speed_mps
    return {"fileType": "Plan", "geoFence": {"circles": circles, "polygons": polygons, "version": 2},
            "groundStation": "usv-guidance", "mission": mission,
            "rallyPoints": {"points": [list(p) for p in m.rally], "version": 2}, "version": 1}


def save_plan(m: Mission, path: str | Path) -> Path:
    """Write ``m`` as a ``.plan`` that QGroundControl opens."""
    path = Path(path)
    path.write_text(json.dumps(plan_dict(m), indent=4, allow_nan=False) + "\n", encoding="utf-8")
    return path
