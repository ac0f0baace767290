"""The ``Guidance`` for a mission, as the daemon builds it once the mission and a first
position are known: the mission's local frame, the chart (the mission's own, or open water
round the waypoints and the boat, ``margin_m`` wide), the planner with the daemon's
parameters, and the per-waypoint speeds, holds and acceptance radii."""

from __future__ import annotations

import dataclasses
import logging

import numpy as np

from usv_guidance.daemon.mission_client import MissionSpec
from usv_guidance.geo import LocalFrame
from usv_guidance.geometry import segment_distance
from usv_guidance.guidance import Guidance
from usv_guidance.planners import make_planner
from usv_guidance.wording import counted

log = logging.getLogger("usv_guidance.daemon")


def resume_index(waypoints_m, own_m: tuple[float, float], seqs=None, current_seq: int | None = None, *,
                 start_m: tuple[float, float] = (0.0, 0.0), margin_m: float = 0.0) -> tuple[int, str]:
    """Where a daemon (re)started mid-mission picks the mission up, and why.

    * The autopilot's current item (MISSION_CURRENT, which the daemon keeps up to date as it
      sails: ``MISSION_SET_CURRENT``), for a mission downloaded from it: the first waypoint
      at or after that item. It survives a daemon restart and knows which lap of a loop.
    * Otherwise the nearest leg: the boat lies closest to the leg from waypoint k-1 to k,
      and sails on to waypoint k -- never back to a waypoint she has passed. The first leg
      runs from ``start_m`` (the mission's home: the local origin, or a scenario's start) to waypoint 0, and wins
      unless another is nearer by more than ``margin_m`` (the safe distance): a boat at
      home starts the mission, even when its last leg also comes home. Of legs equally
      near, the first (a loop's first lap).
    """
    n = len(waypoints_m)
    if seqs is not None and current_seq is not None:
        for k, seq in enumerate(seqs):
            if seq is not None and seq >= current_seq:
                return k, f"the autopilot's current item {current_seq}"
    ends = [tuple(start_m)] + [tuple(w) for w in waypoints_m]
    dist = [segment_distance(own_m, ends[k], ends[k + 1]) for k in range(n)]
    if not dist:
        return 0, "the nearest leg"
    best = int(np.argmin(dist))
    if dist[best] + margin_m >= dist[0]:
        best = 0
    return best, "the nearest leg"


class MissionRefused(Exception):
    """The mission crosses what the chart says is no water for her: each line says where."""

    def __init__(self, problems: list[str]):
        super().__init__(problems[0])
        self.problems = problems


def chart_margin_m(cfg, cell_size_m: float) -> float:
    """Water kept from charted dangers: ``chart_margin_m``, by default her turning radius at
    the cruise speed (``charts.rules.default_margin_m``), at least a cell."""
    from usv_guidance.charts.rules import default_margin_m

    if cfg.chart_margin_m is not None:
        return cfg.chart_margin_m
    return default_margin_m(cfg.cruise_speed_mps, cfg.max_turn_rate_deg_s, cell_size_m)


def build_guidance(cfg, m: MissionSpec, own_lat_deg: float, own_lon_deg: float,
                   current_seq: int | None = None, enc=None) -> tuple[LocalFrame, Guidance]:
    """(frame, guidance) for mission ``m`` with the daemon's config ``cfg`` (``DaemonConfig``),
    picking the mission up where ``resume_index`` says (``current_seq``: the autopilot's
    MISSION_CURRENT, if heard). A mission with no grid of its own (downloaded) gets one round
    its waypoints and the boat, ``margin_m`` wide: open water, but for the nautical chart
    ``enc`` (``charts.rules.ChartFeatures``) if given, against which it is checked first
    (``MissionRefused``)."""
    frame = LocalFrame(*m.origin_deg)
    wps_m = [frame.geodetic2enu(lat, lon) for lat, lon in m.waypoints_deg]
    grid = m.grid
    if grid is None:
        from usv_guidance.mission.chart import chart_around, chart_problems

        own = frame.geodetic2enu(own_lat_deg, own_lon_deg)
        pts = np.array(wps_m + [own, (0.0, 0.0)])
        extent = float((pts.max(axis=0) - pts.min(axis=0) + 2 * cfg.margin_m).max())
        # with a chart, cells fine enough for a channel: no coarser than 10 m
        finest = cfg.safe_distance_m / 2.0 if enc is None else min(cfg.safe_distance_m / 2.0, 10.0)
        cell = cfg.cell_size_m or max(2.0, min(extent / 200.0, finest))
        home_m = frame.geodetic2enu(*m.home_deg) if m.home_deg is not None else (0.0, 0.0)
        fence_margin = cfg.fence_margin_m if cfg.fence_margin_m is not None else cfg.safe_distance_m
        chart = chart_around(frame, wps_m, home_m, border_m=cfg.margin_m, cell_size_m=cell, enc=enc,
                             chart_margin_m=chart_margin_m(cfg, cell), source=m.source, extra_points_m=[own],
                             fences=m.fences, fence_margin_m=fence_margin)
        if enc is not None:
            problems, warnings = chart_problems(chart)
            for w in warnings:
                log.warning("%s", w)
            if problems:
                raise MissionRefused(problems)
        grid = chart.grid
    # the daemon steps once a control period, and a command may take effect a period late
    planner_cfg = dataclasses.replace(cfg.planner, dt_s=1.0 / cfg.rate_hz, latency_s=1.0 / cfg.rate_hz)
    speed = m.speed_mps or cfg.cruise_speed_mps
    planner = make_planner(cfg.planner_name, grid, planner_cfg)
    planner.prepare(wps_m)
    guidance = Guidance(planner, wps_m, speed, m.speeds_mps, m.holds_s, m.acceptances_m)
    home_m = frame.geodetic2enu(*m.home_deg) if m.home_deg is not None else (0.0, 0.0)
    guidance.index, why = resume_index(wps_m, frame.geodetic2enu(own_lat_deg, own_lon_deg), m.seqs, current_seq,
                                       start_m=home_m, margin_m=cfg.safe_distance_m)
    if guidance.index > 0:
        log.info("picking the mission up at waypoint %d of %d (%s)", guidance.index + 1, len(wps_m), why)
    log.info("guidance ready: %s, %.1f m/s, grid %d x %d cells of %.1f m, origin %.6f, %.6f",
             counted(len(wps_m), "waypoint"), speed, grid.width, grid.height, grid.cell_size_m, *m.origin_deg)
    log.info("COLREGS timing at %.1f m/s, safe distance %.0f m: %s", speed, cfg.safe_distance_m,
             planner.timing(speed).describe())
    return frame, guidance
