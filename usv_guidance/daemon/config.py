"""Daemon configuration: a TOML file of ``DaemonConfig`` keys, command-line flags win.

Example (every key optional; defaults in ``core.DaemonConfig``)::

    safe_distance_m = 50.0
    lookahead_s = 90.0         # Eq. (14)'s t; by default derived from the boat (usv_guidance.timing)
    rate_hz = 2.0
    cruise_speed_mps = 2.0
    max_turn_rate_deg_s = 20.0
    max_accel_mps2 = 0.5
    xi = 15.2
    eta = 4.5
    rho0_cells = 2.0
    escape = "wavefront"

A mission given as a scenario file (``--mission FILE.toml``) contributes its
``guidance = "mavlink"`` vessel's route, the grid (the chart: rocks the planner
knows) and ``grid.geo_origin`` as the local frame's origin.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import tomllib
from pathlib import Path

from usv_guidance.daemon.core import PLANNER_KEYS, DaemonConfig, MissionSpec
from usv_guidance.planners.base import PlannerConfig
from usv_guidance.errors import UsvGuidanceError
from usv_guidance.geo import LocalFrame
from usv_guidance.scenario import load_scenario


log = logging.getLogger("usv_guidance.daemon")


def _fields(cls) -> dict:
    """A dataclass's fields by name."""
    return {f.name: f for f in dataclasses.fields(cls)}


class ConfigError(UsvGuidanceError):
    """A daemon configuration file or flag is wrong."""


def load_config(path: Path | None, **overrides) -> DaemonConfig:
    """The configuration of a daemon.toml (flat keys: the daemon's fields and the planner's,
    ``core.PLANNER_KEYS``; ``planner`` names the planner), the flags in ``overrides`` winning."""
    own = _fields(DaemonConfig)
    fields = {name: f for name, f in own.items() if name not in ("planner", "planner_name")}
    planner = PlannerConfig()
    for key, (part, name) in PLANNER_KEYS.items():   # the planner's figures, by their flat keys
        fields[key] = _fields(type(getattr(planner, part)) if part is not None else PlannerConfig)[name]
    fields["planner"] = own["planner_name"]          # in a file, ``planner`` names the planner
    values: dict = {}
    if path is not None:
        try:
            data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
        except FileNotFoundError:
            raise ConfigError("file not found", source=str(path)) from None
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
            raise ConfigError(f"cannot read: {exc}", source=str(path)) from exc
        except RecursionError:
            raise ConfigError("arrays or tables nested too deeply to read", source=str(path)) from None
        for key, value in data.items():
            if key not in fields:
                raise ConfigError(f"unknown key (known: {', '.join(sorted(fields))})", source=str(path), field=key)
            want = fields[key].type
            if "bool" in str(want):
                ok = isinstance(value, bool)
            elif "str" in str(want):
                ok = isinstance(value, str)
            else:
                ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
            if not ok:
                raise ConfigError(f"has the wrong type: {value!r}", source=str(path), field=key)
            values[key] = value
    values.update({k: v for k, v in overrides.items() if v is not None})
    if "planner" in values:
        values["planner_name"] = values.pop("planner")
    try:
        return DaemonConfig.of(**values)
    except (TypeError, ValueError) as exc:
        raise ConfigError(str(exc), source=str(path) if path else "flags") from exc


def mission_from_file(path: Path, config: DaemonConfig, enc=None) -> MissionSpec:
    """A mission from a scenario (.toml) or a QGroundControl file (.plan or QGC WPL 110).

    For a QGroundControl file the fences become the chart (inflated by
    ``fence_margin_m``, default the safe distance), with the nautical chart ``enc`` if
    given (``charts.rules.ChartFeatures``; a mission that crosses what it says is no water
    is refused, with the line ``usv-guidance mission --chart`` prints), and the global path
    around them (A*, line of sight) gives the waypoints the planner sails, with the speeds
    and holds of the route points they lead to.
    """
    if Path(path).suffix.lower() == ".toml":
        return mission_from_scenario(path)
    from usv_guidance.mission import load_mission
    from usv_guidance.mission.chart import build_chart
    from usv_guidance.mission.global_path import plan_global_path

    m = load_mission(path)
    route, warnings = m.route(config.cruise_speed_mps)
    if not route:
        raise ConfigError("the mission has no waypoint a boat can sail", source=str(path), field="mission.items")
    from usv_guidance.mission.chart import chart_problems

    margin = config.fence_margin_m if config.fence_margin_m is not None else config.safe_distance_m
    chart = build_chart(m, margin_m=margin, cell_size_m=config.cell_size_m, default_speed_mps=config.cruise_speed_mps,
                        enc=enc, chart_margin_m=config.chart_margin_m, turn_rate_deg_s=config.max_turn_rate_deg_s)
    problems, chart_warnings = chart_problems(chart)
    for w in chart_warnings:
        log.warning("%s: %s", path, w)
    if problems:
        more = f" (and {len(problems) - 1} more: usv-guidance mission --chart lists them)" if len(problems) > 1 else ""
        raise ConfigError(f"refused: {problems[0]}{more}", source=str(path), field="mission")
    gp = plan_global_path(chart)
    wps = tuple(chart.frame.enu2geodetic(e, n) for e, n in gp.points_m)
    last_of_leg = {k: i for i, k in enumerate(gp.route_index)}
    holds = tuple(route[k].hold_s if last_of_leg[k] == i else None for i, k in enumerate(gp.route_index))
    accepts = tuple(route[k].acceptance_m if last_of_leg[k] == i else None for i, k in enumerate(gp.route_index))
    speeds = tuple(route[k].speed_mps for k in gp.route_index)
    for w in m.warnings + warnings:
        log.warning("%s: %s", path, w)
    return MissionSpec((chart.frame.lat0_deg, chart.frame.lon0_deg), wps, route[0].speed_mps, chart.grid, str(path),
                       speeds, holds, accepts, world_known=enc is not None or not m.fences.empty)


def mission_from_scenario(path: Path) -> MissionSpec:
    scn = load_scenario(path)
    boats = [v for v in scn.vessels if v.guidance == "mavlink"]
    if len(boats) != 1:
        raise ConfigError(f"needs exactly one vessel with guidance = \"mavlink\", found {len(boats)}",
                          source=str(path), field="vessel")
    if scn.grid.geo_origin is None:
        raise ConfigError("a mission needs grid.geo_origin", source=str(path), field="grid.geo_origin")
    if not boats[0].route_m:
        raise ConfigError("the mavlink vessel has no goal_m or waypoints_m: no mission to sail", source=str(path),
                          field="goal_m")
    frame = LocalFrame(*scn.grid.geo_origin)
    wps = tuple(frame.enu2geodetic(e, n) for e, n in boats[0].route_m)
    # the first leg starts where the boat does, not at the grid's geodetic origin
    # a scenario's grid is the world its author declared, open water or not
    return MissionSpec(scn.grid.geo_origin, wps, boats[0].speed_mps, scn.grid.build(), str(path),
                       home_deg=frame.enu2geodetic(*boats[0].start_m), world_known=True)
