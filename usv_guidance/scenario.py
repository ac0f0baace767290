"""Scenario files (TOML): schema, loading and validation.

A scenario is data shared by the simulator, the evaluation tools, the SITL and
the tests. Every key is checked; a key the loader does not know is refused so a
typo never silently changes a run. Example and defaults::

    name = "head-on"
    dt_s = 1.0                 # control and simulation step
    max_time_s = 600.0
    safe_distance_m = 3.0      # the paper's m
    collision_distance_m = 0.5 # vessel-vessel separation below this is a collision
    lookahead_s = 60.0         # optional: Eq. (14)'s t; default derived from the vessel (timing.py)
    [grid]
    cell_size_m = 1.0
    width = 20                 # cells along east
    height = 20                # cells along north
    origin_m = [0.0, 0.0]      # local east/north of the south-west corner
    obstacles = [[11, 12]]     # occupied cells [ix, iy]
    obstacle_circles = [[5.0, 5.0, 1.5]]            # [east_m, north_m, radius_m]
    obstacle_polygons = [[[1, 1], [3, 1], [2, 3]]]  # vertices [east_m, north_m]
    geo_origin = [59.9, 10.7]  # optional lat, lon of local (0, 0)
    [planner]                  # optional: LSDA-APF parameters (Table 2 defaults)
    xi = 15.2
    eta = 4.5
    rho0_cells = 2.0
    escape = "wavefront"       # or "virtual" (the paper's Eq. 11 as written)
    rule17_may_tcpa_s = 40.0   # optional overrides of the derived Rule 17 times and stall time
    rule17_must_tcpa_s = 25.0
    stall_s = 20.0
    [[vessel]]
    name = "USV1"
    start_m = [0.5, 0.5]
    goal_m = [19.5, 19.5]      # required unless guidance = "straight" (or "mavlink": a mission may come by MAVLink)
    waypoints_m = [[5.0, 12.0]] # optional waypoints before the goal, in order
    speed_mps = 1.0            # or speed_kn (1 kn = 1852/3600 m/s)
    heading_deg = 45.0         # default: toward the goal (north for a straight vessel without one)
    guidance = "lsda-apf"      # "lsda-apf" | "apf" | "straight" | "mavlink" (SITL only)
    mmsi = 257000001
    max_turn_rate_deg_s = 90.0 # default: kinematics.MODEL_BOAT, or SMALL_BOAT (20) for "mavlink"
    max_accel_mps2 = 1.0       # default: MODEL_BOAT, or SMALL_BOAT (0.5) for "mavlink"
    length_m = 12.0            # optional hull size, sent in AIS by the SITL
    beam_m = 4.0
    stop_at_s = 120.0          # straight vessels only: she stops at this time (a ship that stops)

    [sea]                      # optional: the imperfect world (usv_guidance.sea.spec has every key)
    seed = 7

The SITL (``usv-sitl``) flies the vessel with ``guidance = "mavlink"`` from MAVLink
commands; it needs ``grid.geo_origin``. Every other vessel is traffic.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from usv_guidance.encounters import EncounterParams
from usv_guidance.errors import ScenarioError
from usv_guidance.geometry import bearing_deg
from usv_guidance.grid import OccupancyGrid, inflate_cells
from usv_guidance.kinematics import MODEL_BOAT, SMALL_BOAT
from usv_guidance.sea.spec import SeaSpec, parse_sea
from usv_guidance.units import KNOT_MPS
from usv_guidance.limits import (MAX_ACCEL_MPS2, MAX_DISTANCE_M, MAX_HEADINGS, MAX_SPEED_MPS, MAX_TURN_RATE_DEG_S,
                                 MIN_ACCEL_MPS2, MIN_TURN_RATE_DEG_S, grid_problem, steps_problem)

GUIDANCE_KINDS = ("lsda-apf", "apf", "straight", "mavlink")
PLANNER_KEYS = {"xi", "eta", "rho0_cells", "escape", "n_headings", "rule17_may_tcpa_s", "rule17_must_tcpa_s",
                "escape_exit_fraction", "stall_s"}


@dataclass(frozen=True)
class GridSpec:
    cell_size_m: float = 1.0
    width: int = 20
    height: int = 20
    origin_m: tuple[float, float] = (0.0, 0.0)
    obstacles: tuple[tuple[int, int], ...] = ()
    obstacle_circles: tuple[tuple[float, float, float], ...] = ()
    obstacle_polygons: tuple[tuple[tuple[float, float], ...], ...] = ()
    geo_origin: tuple[float, float] | None = None
    chart: "ChartSpec | None" = None     # a [chart]: S-57 cells as rocks (charts.scenario_chart)
    # The water the planners keep from the obstacles above (their prudence, not the rock: a vessel
    # grounds on the obstacles themselves). [grid] margin_m; when not given, 0 in still water (the
    # paper's obstacles are known exactly and its scenarios are drawn to them) and, at sea, what
    # the daemon keeps from a charted danger (charts.rules.default_margin_m of the first guided
    # vessel: her turning radius, at least a cell): a hull that turns more slowly than its model and
    # a position fix with noise must not graze a rock the plan passed at a metre.
    margin_m: float = 0.0

    def _obstacles(self) -> OccupancyGrid:
        grid = OccupancyGrid(self.width, self.height, self.cell_size_m, self.origin_m)
        grid.mark_cells(self.obstacles)
        for e, n, r in self.obstacle_circles:
            grid.mark_circle((e, n), r)
        for poly in self.obstacle_polygons:
            grid.mark_polygon(poly)
        return grid

    def _charted(self, inflated: bool) -> OccupancyGrid:
        grid = self._obstacles()
        if inflated and self.margin_m > 0:
            grid = OccupancyGrid.from_array(inflate_cells(grid.occupied, self.margin_m, self.cell_size_m),
                                            self.cell_size_m, self.origin_m)
        if self.chart is not None:
            aground, planned = self.chart.rasters(self.geo_origin, self.width, self.height, self.cell_size_m,
                                                  self.origin_m)
            return OccupancyGrid.from_array(grid.occupied | (planned if inflated else aground), self.cell_size_m,
                                            self.origin_m)
        return grid

    def build(self) -> OccupancyGrid:
        """The grid the planners see: the obstacles with ``margin_m``, and a chart's dangers with its margin."""
        return self._charted(inflated=True)

    @property
    def has_margin(self) -> bool:
        """Whether the planners' grid is wider than the rocks (``build`` and ``build_hard`` differ)."""
        return self.chart is not None or self.margin_m > 0

    def build_hard(self) -> OccupancyGrid:
        """The grid a vessel grounds on: the obstacles, and where the chart is no water for her
        draft alone (the clearance and the margins are the planner's prudence, not the sea bed).
        Without a chart or a margin, ``build()``."""
        return self._charted(inflated=False)


@dataclass(frozen=True)
class VesselSpec:
    name: str
    start_m: tuple[float, float]
    goal_m: tuple[float, float] | None
    speed_mps: float
    heading_deg: float
    guidance: str
    mmsi: int | None = None
    max_turn_rate_deg_s: float = MODEL_BOAT.max_turn_rate_deg_s   # the model's defaults (kinematics)
    max_accel_mps2: float = MODEL_BOAT.max_accel_mps2
    waypoints_m: tuple[tuple[float, float], ...] = ()
    length_m: float | None = None
    beam_m: float | None = None
    stop_at_s: float | None = None      # a straight vessel stops dead in the water at this time

    @property
    def guided(self) -> bool:
        return self.guidance != "straight"

    @property
    def route_m(self) -> list[tuple[float, float]]:
        """Waypoints then the goal: the legs the vessel sails."""
        return list(self.waypoints_m) + ([self.goal_m] if self.goal_m is not None else [])


@dataclass(frozen=True)
class Scenario:
    name: str
    grid: GridSpec
    vessels: tuple[VesselSpec, ...]
    dt_s: float = 1.0
    max_time_s: float = 600.0
    safe_distance_m: float = EncounterParams.safe_distance_m   # the paper's m (encounters)
    collision_distance_m: float = 0.5
    lookahead_s: float | None = None   # None: derived per vessel (usv_guidance.timing)
    planner: dict[str, Any] = field(default_factory=dict)
    description: str = ""
    source: str = "<scenario>"
    sea: SeaSpec | None = None   # a [sea]: the imperfect world (usv_guidance.sea); None: a perfect one

    def sitl_boat(self) -> VesselSpec:
        """The boat a SITL sails for a companion (``usv-sitl``, ``usv-guidance demo``): the one
        vessel with ``guidance = "mavlink"``, on a grid with a geodetic origin; a ScenarioError
        naming the field otherwise. A vessel without an MMSI carries no AIS: only the SITL's
        radar (``usv-sitl --radar-out``) shows her."""
        boats = [v for v in self.vessels if v.guidance == "mavlink"]
        if len(boats) != 1:
            raise ScenarioError(f"needs exactly one vessel with guidance = \"mavlink\" (the boat a SITL sails), "
                                f"found {len(boats)}", source=self.source, field="vessel")
        if self.grid.geo_origin is None:
            raise ScenarioError("the SITL needs grid.geo_origin (lat, lon of local 0, 0)", source=self.source,
                                field="grid.geo_origin")
        return boats[0]


# --- reading helpers: each names the field it complains about -------------------
class _Reader:
    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, fld: str, message: str) -> ScenarioError:
        return ScenarioError(message, source=self.source, field=fld)

    def keys(self, table: dict, allowed: set[str], where: str) -> None:
        for key in table:
            if key not in allowed:
                prefix = f"{where}." if where else ""
                raise self.fail(f"{prefix}{key}", f"unknown key (known: {', '.join(sorted(allowed))})")

    def number(self, table: dict, key: str, fld: str, default=None, *, positive=False, minimum=None, maximum=None):
        if key not in table:
            if default is None:
                raise self.fail(fld, "is required")
            return float(default)
        return self.check_number(table[key], fld, positive=positive, minimum=minimum, maximum=maximum)

    def check_number(self, value, fld: str, *, positive=False, minimum=None, maximum=None) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(fld, f"must be a number, not {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise self.fail(fld, f"must be finite, not {value}")
        if positive and value <= 0:
            raise self.fail(fld, f"must be positive, not {value:g}")
        if minimum is not None and value < minimum:
            raise self.fail(fld, f"must be at least {minimum:g}, not {value:g}")
        if maximum is not None and value > maximum:
            raise self.fail(fld, f"must be at most {maximum:g}, not {value:g}")
        return value

    def integer(self, table: dict, key: str, fld: str, default=None, *, minimum=None, maximum=None) -> int:
        if key not in table:
            if default is None:
                raise self.fail(fld, "is required")
            return int(default)
        value = table[key]
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(fld, f"must be a whole number, not {value!r}")
        if minimum is not None and value < minimum:
            raise self.fail(fld, f"must be at least {minimum}, not {value}")
        if maximum is not None and value > maximum:
            raise self.fail(fld, f"must be at most {maximum}, not {value}")
        return value

    def pair(self, value, fld: str) -> tuple[float, float]:
        if (not isinstance(value, list) or len(value) != 2
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value)):
            raise self.fail(fld, f"must be a pair of numbers [a, b], not {value!r}")
        a, b = float(value[0]), float(value[1])
        if not (math.isfinite(a) and math.isfinite(b)):
            raise self.fail(fld, "must be finite")
        if max(abs(a), abs(b)) > MAX_DISTANCE_M:
            raise self.fail(fld, f"must lie within {MAX_DISTANCE_M:g} m of the origin, not {[a, b]}")
        return a, b


def read_scenario_table(path: str | Path) -> dict:
    """The TOML table of a scenario file, unchecked; a file that cannot be read or parsed is a
    ``ScenarioError`` naming it."""
    path = Path(path)
    source = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError("file not found", source=source) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"cannot read: {exc}", source=source) from exc
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"not valid TOML: {exc}", source=source) from exc
    except RecursionError:
        raise ScenarioError("arrays or tables nested too deeply to read", source=source) from None


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file; every problem is a ``ScenarioError`` naming the field."""
    return parse_scenario(read_scenario_table(path), source=str(path))


def parse_scenario(data: dict, source: str = "<scenario>") -> Scenario:
    r = _Reader(source)
    r.keys(data, {"name", "description", "dt_s", "max_time_s", "safe_distance_m", "collision_distance_m",
                  "lookahead_s", "grid", "vessel", "planner", "chart", "sea"}, "")
    name = data.get("name", Path(source).stem)
    if not isinstance(name, str) or not name:
        raise r.fail("name", "must be a non-empty string")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise r.fail("description", "must be a string")
    dt_s = r.number(data, "dt_s", "dt_s", 1.0, positive=True)
    max_time_s = r.number(data, "max_time_s", "max_time_s", 600.0, positive=True)
    problem = steps_problem(max_time_s, dt_s)
    if problem:
        raise r.fail("max_time_s", problem)
    safe = r.number(data, "safe_distance_m", "safe_distance_m", EncounterParams.safe_distance_m, positive=True, maximum=MAX_DISTANCE_M)
    coll = r.number(data, "collision_distance_m", "collision_distance_m", 0.5, positive=True)
    lookahead = (r.number(data, "lookahead_s", "lookahead_s", 0.0, minimum=0.0, maximum=max_time_s)
                 if "lookahead_s" in data else None)
    if coll >= safe:
        raise r.fail("collision_distance_m", f"must be smaller than safe_distance_m ({safe:g})")

    grid_table = data.get("grid")
    vessel_tables = data.get("vessel")
    chart = None
    if "chart" in data:
        if not isinstance(vessel_tables, list) or not vessel_tables:
            raise r.fail("vessel", "at least one [[vessel]] is required")
        chart, grid_table, vessel_tables = _parse_chart(r, data["chart"], grid_table, vessel_tables, safe)
    elif not isinstance(grid_table, dict):
        raise r.fail("grid", "a [grid] table is required")
    grid = _parse_grid(r, grid_table, chart)
    occ = grid.build_hard()      # a vessel may start or sail to within the planner's margin, not on a rock

    planner = data.get("planner", {})
    if not isinstance(planner, dict):
        raise r.fail("planner", "must be a table")
    r.keys(planner, PLANNER_KEYS, "planner")
    for key, value in planner.items():
        if key == "escape":
            if value not in ("wavefront", "virtual"):
                raise r.fail("planner.escape", f"must be \"wavefront\" or \"virtual\", not {value!r}")
        elif key == "n_headings":
            r.integer(planner, key, "planner.n_headings", minimum=4, maximum=MAX_HEADINGS)
        else:
            r.number(planner, key, f"planner.{key}", positive=key in {"xi", "rho0_cells", "escape_exit_fraction"},
                     minimum=0.0)

    if not isinstance(vessel_tables, list) or not vessel_tables:
        raise r.fail("vessel", "at least one [[vessel]] is required")
    vessels = []
    names = set()
    for i, vt in enumerate(vessel_tables):
        v = _parse_vessel(r, vt, i, occ)
        if v.name in names:
            raise r.fail(f"vessel[{i}].name", f"duplicate vessel name {v.name!r}")
        names.add(v.name)
        vessels.append(v)

    def default_margin() -> float:
        """What the daemon keeps from a charted danger (``charts.rules.default_margin_m``), for
        the first guided vessel: a chart's margin when the [chart] gives none, and the rocks'
        at sea."""
        from usv_guidance.charts.rules import default_margin_m

        first = next((v for v in vessels if v.guided), vessels[0])
        return default_margin_m(first.speed_mps, first.max_turn_rate_deg_s, grid.cell_size_m)

    if grid.chart is not None and grid.chart.margin_m is None:
        grid = replace(grid, chart=replace(grid.chart, margin_m=default_margin()))
    sea = parse_sea(r, data["sea"]) if "sea" in data else None
    if "margin_m" in grid_table:
        grid = replace(grid, margin_m=r.number(grid_table, "margin_m", "grid.margin_m", minimum=0.0,
                                               maximum=MAX_DISTANCE_M))
    elif sea is not None and (grid.obstacles or grid.obstacle_circles or grid.obstacle_polygons):
        grid = replace(grid, margin_m=default_margin())
    return Scenario(name, grid, tuple(vessels), dt_s, max_time_s, safe, coll, lookahead, dict(planner),
                    description, source, sea)


_DEG_KEYS = {"start_deg": "start_m", "goal_deg": "goal_m", "waypoints_deg": "waypoints_m"}


def _parse_chart(r: _Reader, t, grid_table, vessel_tables: list, safe_m: float):
    """(ChartSpec, the [grid] table, the vessel tables in metres) of a scenario with a [chart]:
    cells resolved against the scenario's folder and read now (a bad cell is this file's
    error), positions in degrees projected into the frame at the geodetic origin, and the
    grid sized round them unless a [grid] gives width and height."""
    from usv_guidance.charts.enc import ChartError
    from usv_guidance.charts.scenario_chart import ChartSpec
    from usv_guidance.geo import LocalFrame

    if not isinstance(t, dict):
        raise r.fail("chart", "must be a table")
    r.keys(t, {"enc", "draft_m", "ukc_m", "air_draft_m", "cell_size_m", "margin_m", "border_m"}, "chart")
    enc = t.get("enc")
    if isinstance(enc, str):
        enc = [enc]
    if not isinstance(enc, list) or not enc or not all(isinstance(e, str) and e for e in enc):
        raise r.fail("chart.enc", "must be a list of S-57 cell paths (.000)")
    here = Path(r.source).parent if r.source and not r.source.startswith("<") else Path(".")
    cells = tuple(str(p if p.is_absolute() else (here / p).resolve()) for p in (Path(e) for e in enc))
    draft = r.number(t, "draft_m", "chart.draft_m", minimum=0.0, maximum=100.0)
    ukc = r.number(t, "ukc_m", "chart.ukc_m", 0.5, minimum=0.0, maximum=100.0)
    air = r.number(t, "air_draft_m", "chart.air_draft_m", minimum=0.0, maximum=1000.0) if "air_draft_m" in t else None
    cell = r.number(t, "cell_size_m", "chart.cell_size_m", 10.0, positive=True, maximum=MAX_DISTANCE_M)
    margin = (r.number(t, "margin_m", "chart.margin_m", minimum=0.0, maximum=MAX_DISTANCE_M) if "margin_m" in t
              else None)    # derived from the first guided vessel once the vessels are read
    border = r.number(t, "border_m", "chart.border_m", 500.0, minimum=0.0, maximum=MAX_DISTANCE_M)
    spec = ChartSpec(cells, draft, ukc, air, cell, margin, border)
    try:
        spec.features()
    except ChartError as exc:
        raise r.fail("chart.enc", str(exc)) from None
    grid_table = dict(grid_table) if isinstance(grid_table, dict) else {}
    if "geo_origin" in grid_table:
        origin = r.pair(grid_table["geo_origin"], "grid.geo_origin")
    else:
        first = vessel_tables[0] if isinstance(vessel_tables[0], dict) else {}
        if "start_deg" not in first:
            raise r.fail("vessel[0].start_deg", "a scenario with a [chart] and no grid.geo_origin needs the first "
                                                "vessel's start_deg = [lat, lon]")
        origin = _lat_lon(r, first["start_deg"], "vessel[0].start_deg")
    frame = LocalFrame(*origin)
    out_tables, points, scenery = [], [], []
    for i, vt in enumerate(vessel_tables):
        if not isinstance(vt, dict):
            raise r.fail(f"vessel[{i}]", "must be a table")
        vt = dict(vt)
        for deg_key, m_key in _DEG_KEYS.items():
            if deg_key not in vt:
                continue
            if m_key in vt:
                raise r.fail(f"vessel[{i}].{deg_key}", f"give {deg_key} or {m_key}, not both")
            value = vt.pop(deg_key)
            if deg_key == "waypoints_deg":
                if not isinstance(value, list):
                    raise r.fail(f"vessel[{i}].waypoints_deg", "must be a list of [lat, lon]")
                vt[m_key] = [list(frame.geodetic2enu(*_lat_lon(r, w, f"vessel[{i}].waypoints_deg[{k}]")))
                             for k, w in enumerate(value)]
            else:
                vt[m_key] = list(frame.geodetic2enu(*_lat_lon(r, value, f"vessel[{i}].{deg_key}")))
        mine = []
        for key in ("start_m", "goal_m"):
            if key in vt:
                mine.append(r.pair(vt[key], f"vessel[{i}].{key}"))
        for k, w in enumerate(vt.get("waypoints_m", []) if isinstance(vt.get("waypoints_m"), list) else []):
            mine.append(r.pair(w, f"vessel[{i}].waypoints_m[{k}]"))
        # the grid holds the guided vessels' waters; a straight ship may sail on beyond it
        (points if vt.get("guidance", "lsda-apf") != "straight" else scenery).extend(mine)
        out_tables.append(vt)
    points = points or scenery
    if points:
        store = spec.store(origin)
        if not any(store.covers_m((e - border, n - border), (e + border, n + border)) for e, n in points):
            raise r.fail("chart.enc", f"no cell of the chart ({spec.features().cells.describe()}) overlaps the "
                                      "scenario's waters")
    grid_table["geo_origin"] = list(origin)
    grid_table.setdefault("cell_size_m", cell)
    if "width" not in grid_table or "height" not in grid_table:
        from usv_guidance.mission.chart import detour_box_m

        pts = np.array(points, dtype=float)
        c = float(grid_table["cell_size_m"]) if isinstance(grid_table["cell_size_m"], (int, float)) else cell
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        for vt in out_tables:     # room for each guided vessel's way round what the chart puts in it
            if vt.get("guidance", "lsda-apf") != "straight" and "start_m" in vt and "goal_m" in vt:
                legs = [vt["start_m"], *vt.get("waypoints_m", []), vt["goal_m"]]
                dlo, dhi = detour_box_m(spec.store(origin), legs)
                lo, hi = np.minimum(lo, dlo), np.maximum(hi, dhi)
        lo, hi = lo - border, hi + border
        grid_table.setdefault("origin_m", [float(lo[0]), float(lo[1])])
        ox, oy = (float(v) for v in grid_table["origin_m"])
        grid_table["width"] = max(1, int(math.ceil((hi[0] - ox) / c)))
        grid_table["height"] = max(1, int(math.ceil((hi[1] - oy) / c)))
    return spec, grid_table, out_tables


def _lat_lon(r: _Reader, value, fld: str) -> tuple[float, float]:
    lat, lon = r.pair(value, fld)
    if not (-90 <= lat <= 90 and -180 <= lon <= 180):
        raise r.fail(fld, f"must be [lat, lon] with lat in [-90, 90] and lon in [-180, 180], not {[lat, lon]}")
    return lat, lon


def _parse_grid(r: _Reader, t: dict, chart: "ChartSpec | None" = None) -> GridSpec:
    r.keys(t, {"cell_size_m", "width", "height", "origin_m", "obstacles", "obstacle_circles",
               "obstacle_polygons", "geo_origin", "margin_m"}, "grid")
    cell = r.number(t, "cell_size_m", "grid.cell_size_m", 1.0, positive=True, maximum=MAX_DISTANCE_M)
    width = r.integer(t, "width", "grid.width", minimum=1)
    height = r.integer(t, "height", "grid.height", minimum=1)
    problem = grid_problem(width, height, cell)
    if problem:
        raise r.fail("grid", problem)
    origin = r.pair(t["origin_m"], "grid.origin_m") if "origin_m" in t else (0.0, 0.0)
    obstacles = []
    raw = t.get("obstacles", [])
    if not isinstance(raw, list):
        raise r.fail("grid.obstacles", "must be a list of [ix, iy] cells")
    for j, cell_ix in enumerate(raw):
        fld = f"grid.obstacles[{j}]"
        if (not isinstance(cell_ix, list) or len(cell_ix) != 2
                or any(isinstance(v, bool) or not isinstance(v, int) for v in cell_ix)):
            raise r.fail(fld, f"must be a cell [ix, iy] of whole numbers, not {cell_ix!r}")
        ix, iy = cell_ix
        if not (0 <= ix < width and 0 <= iy < height):
            raise r.fail(fld, f"cell [{ix}, {iy}] is outside the {width} x {height} grid")
        obstacles.append((ix, iy))
    circles = []
    raw = t.get("obstacle_circles", [])
    if not isinstance(raw, list):
        raise r.fail("grid.obstacle_circles", "must be a list of [east_m, north_m, radius_m]")
    for j, c in enumerate(raw):
        fld = f"grid.obstacle_circles[{j}]"
        if not isinstance(c, list) or len(c) != 3 or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in c):
            raise r.fail(fld, f"must be [east_m, north_m, radius_m], not {c!r}")
        east, north = r.pair(c[:2], f"{fld} centre")
        radius = r.check_number(c[2], f"{fld} radius_m", positive=True, maximum=MAX_DISTANCE_M)
        circles.append((east, north, radius))
    polygons = []
    raw = t.get("obstacle_polygons", [])
    if not isinstance(raw, list):
        raise r.fail("grid.obstacle_polygons", "must be a list of polygons")
    for j, poly in enumerate(raw):
        fld = f"grid.obstacle_polygons[{j}]"
        if not isinstance(poly, list) or len(poly) < 3:
            raise r.fail(fld, "a polygon needs at least three [east_m, north_m] vertices")
        polygons.append(tuple(r.pair(p, f"{fld}[{k}]") for k, p in enumerate(poly)))
    geo = None
    if "geo_origin" in t:
        geo = r.pair(t["geo_origin"], "grid.geo_origin")
        if not (-90 <= geo[0] <= 90 and -180 <= geo[1] <= 180):
            raise r.fail("grid.geo_origin", f"lat must be in [-90, 90] and lon in [-180, 180], not {list(geo)}")
    if chart is not None:
        store = chart.store(geo)
        hi = (origin[0] + width * cell, origin[1] + height * cell)
        if not store.covers_m(origin, hi):
            raise r.fail("chart.enc", f"no cell of the chart ({store.features.cells.describe()}) overlaps the "
                                      "scenario's grid")
    return GridSpec(cell, width, height, origin, tuple(obstacles), tuple(circles), tuple(polygons), geo, chart)


def _parse_vessel(r: _Reader, t, i: int, occ: OccupancyGrid) -> VesselSpec:
    where = f"vessel[{i}]"
    if not isinstance(t, dict):
        raise r.fail(where, "must be a table")
    r.keys(t, {"name", "start_m", "goal_m", "waypoints_m", "speed_mps", "speed_kn", "heading_deg", "guidance",
               "mmsi", "max_turn_rate_deg_s", "max_accel_mps2", "length_m", "beam_m", "stop_at_s"}, where)
    name = t.get("name", f"V{i + 1}")
    if not isinstance(name, str) or not name:
        raise r.fail(f"{where}.name", "must be a non-empty string")
    guidance = t.get("guidance", "lsda-apf")
    if guidance not in GUIDANCE_KINDS:
        raise r.fail(f"{where}.guidance", f"must be one of {', '.join(GUIDANCE_KINDS)}, not {guidance!r}")
    if "start_m" not in t:
        raise r.fail(f"{where}.start_m", "is required")
    start = r.pair(t["start_m"], f"{where}.start_m")
    guided = guidance != "straight"
    if guided and not occ.contains(*start):
        raise r.fail(f"{where}.start_m", f"{list(start)} is outside the grid")
    if occ.is_occupied(*start):
        raise r.fail(f"{where}.start_m", f"{list(start)} is inside an obstacle")
    goal = None
    if "goal_m" in t:
        goal = r.pair(t["goal_m"], f"{where}.goal_m")
        if guided and not occ.contains(*goal):
            raise r.fail(f"{where}.goal_m", f"{list(goal)} is outside the grid")
        if guided and occ.is_occupied(*goal):
            raise r.fail(f"{where}.goal_m", f"{list(goal)} is inside an obstacle")
    elif guided and guidance != "mavlink":   # a MAVLink boat may get its mission over MAVLink instead
        raise r.fail(f"{where}.goal_m", f"is required for guidance = {guidance!r}")
    waypoints = []
    raw = t.get("waypoints_m", [])
    if not isinstance(raw, list):
        raise r.fail(f"{where}.waypoints_m", "must be a list of [east_m, north_m]")
    for k, w in enumerate(raw):
        wp = r.pair(w, f"{where}.waypoints_m[{k}]")
        if guided and not occ.contains(*wp):
            raise r.fail(f"{where}.waypoints_m[{k}]", f"{list(wp)} is outside the grid")
        if guided and occ.is_occupied(*wp):
            raise r.fail(f"{where}.waypoints_m[{k}]", f"{list(wp)} is inside an obstacle")
        waypoints.append(wp)
    if waypoints and goal is None:
        raise r.fail(f"{where}.goal_m", "is required when waypoints_m is given")
    if "speed_mps" in t and "speed_kn" in t:
        raise r.fail(f"{where}.speed_kn", "give speed_mps or speed_kn, not both")
    if "speed_kn" in t:
        speed = r.number(t, "speed_kn", f"{where}.speed_kn", positive=True, maximum=MAX_SPEED_MPS / KNOT_MPS) * KNOT_MPS
    else:
        speed = r.number(t, "speed_mps", f"{where}.speed_mps", positive=True, maximum=MAX_SPEED_MPS)
    if "heading_deg" in t:
        heading = r.number(t, "heading_deg", f"{where}.heading_deg") % 360.0
    elif goal is not None:
        first = waypoints[0] if waypoints else goal
        heading = float(bearing_deg(first[0] - start[0], first[1] - start[1]))
    else:
        heading = 0.0
    mmsi = None
    if "mmsi" in t:
        mmsi = r.integer(t, "mmsi", f"{where}.mmsi", minimum=0)
        if mmsi > 999_999_999:
            raise r.fail(f"{where}.mmsi", f"must have at most 9 digits, not {mmsi}")
    hull = SMALL_BOAT if guidance == "mavlink" else MODEL_BOAT   # the daemon's hull for the SITL's boat
    turn = r.number(t, "max_turn_rate_deg_s", f"{where}.max_turn_rate_deg_s", hull.max_turn_rate_deg_s, positive=True,
                    minimum=MIN_TURN_RATE_DEG_S, maximum=MAX_TURN_RATE_DEG_S)
    accel = r.number(t, "max_accel_mps2", f"{where}.max_accel_mps2", hull.max_accel_mps2, positive=True,
                     minimum=MIN_ACCEL_MPS2, maximum=MAX_ACCEL_MPS2)
    length = r.number(t, "length_m", f"{where}.length_m", positive=True, maximum=MAX_DISTANCE_M) if "length_m" in t else None
    beam = r.number(t, "beam_m", f"{where}.beam_m", positive=True, maximum=MAX_DISTANCE_M) if "beam_m" in t else None
    stop = None
    if "stop_at_s" in t:
        if guidance != "straight":
            raise r.fail(f"{where}.stop_at_s", f"is for a straight (scripted) vessel, not guidance = {guidance!r}")
        stop = r.number(t, "stop_at_s", f"{where}.stop_at_s", minimum=0.0)
    return VesselSpec(name, start, goal, speed, heading, guidance, mmsi, turn, accel, tuple(waypoints), length, beam,
                      stop)
