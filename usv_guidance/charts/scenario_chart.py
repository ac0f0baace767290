"""A scenario's ``[chart]``: the S-57 cells it sails in and the vessel they are read for.

::

    [chart]
    enc = ["path/US4MD81M.000"]   # relative to the scenario file, or absolute
    draft_m = 2.0
    ukc_m = 0.5                   # optional, default 0.5
    air_draft_m = 12.0            # optional: bridges and cables lower than this are hazards
    cell_size_m = 10.0            # optional, default 10
    margin_m = 25.0               # optional: water kept from charted dangers; default the first guided
                                  # vessel's turning radius, at least a cell (charts.rules.default_margin_m)
    border_m = 500.0              # optional: open water round the vessels' points on the grid; default 500

With a chart the ``[grid]`` table is optional: the grid is the box round every guided
vessel's start, waypoints and goal (a straight ship may sail on beyond it), and the coarse way round what the chart puts between a guided
vessel's (``mission.chart.detour_box_m``), plus ``border_m``, at ``cell_size_m``, its geodetic origin the
first vessel's start (or ``grid.geo_origin``). Its cells that are no water for her (land,
shallow for draft + clearance, hazards, uncharted: ``charts.store``) are rocks to the
planner, inflated by ``margin_m``; a vessel grounds only where the chart is no water for her
draft alone (the clearance and the margin are prudence, not the sea bed).

Reading a cell costs about a second: the features and each window's raster are kept per
process (a suite runs many scenarios in one chart).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

DEFAULT_CELL_M = 10.0
DEFAULT_BORDER_M = 500.0
DEFAULT_UKC_M = 0.5


@dataclass(frozen=True)
class ChartSpec:
    enc: tuple[str, ...]
    draft_m: float
    ukc_m: float = DEFAULT_UKC_M
    air_draft_m: float | None = None
    cell_size_m: float = DEFAULT_CELL_M
    margin_m: float | None = None      # None until the scenario's vessels give it
    border_m: float = DEFAULT_BORDER_M

    def vessel(self):
        from usv_guidance.charts.rules import ChartVessel

        return ChartVessel(self.draft_m, self.ukc_m, self.air_draft_m)

    def features(self):
        return _features(self.enc, self.vessel())

    def store(self, geo_origin):
        """The chart's ``ChartStore`` in the frame at ``geo_origin`` (kept per process)."""
        return _store(self, tuple(geo_origin))

    def rasters(self, geo_origin, width: int, height: int, cell_size_m: float, origin_m) -> tuple[np.ndarray, np.ndarray]:
        """(aground, planned): the window's cells where she touches (no water for her draft
        alone, no clearance), and those the planner keeps off (no water for draft + clearance,
        and within the margin of it). Read-only arrays, shared within the process."""
        return _rasters(self, tuple(geo_origin), int(width), int(height), float(cell_size_m),
                        (float(origin_m[0]), float(origin_m[1])))


@functools.lru_cache(maxsize=8)
def _features(enc: tuple[str, ...], vessel):
    from usv_guidance.charts.rules import read_chart

    return read_chart(list(enc), vessel)


@functools.lru_cache(maxsize=16)
def _store(spec: ChartSpec, geo_origin: tuple[float, float]):
    from usv_guidance.charts.store import ChartStore
    from usv_guidance.geo import LocalFrame

    return ChartStore(spec.features(), LocalFrame(*geo_origin))


@functools.lru_cache(maxsize=16)
def _rasters(spec: ChartSpec, geo_origin, width, height, cell, origin):
    from usv_guidance.grid import inflate_cells

    import dataclasses

    charted = _store(spec, geo_origin).rasterise(width, height, cell, origin)
    inflated = inflate_cells(charted, spec.margin_m or 0.0, cell)
    bare = dataclasses.replace(spec, ukc_m=0.0)
    aground = charted if bare == spec else _store(bare, geo_origin).rasterise(width, height, cell, origin)
    aground.setflags(write=False)
    inflated.setflags(write=False)
    return aground, inflated
