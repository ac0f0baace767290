"""Which charted features a vessel must keep off: S-57 objects read for a draft, an
under-keel clearance and an air draft.

Every feature the rules keep is one of four classes:

* ``land``: LNDARE (points, lines and areas), and the other skin-of-the-earth objects that
  are no water: PONTON, HULKES, FLODOC (S-57 Group 1).
* ``shallow``: a depth area (DEPARE) or dredged area (DRGARE) whose least depth DRVAL1 is
  less than the safety depth (draft + under-keel clearance); one with no DRVAL1 (its depth
  is unknown, which S-52 shows as dangerous); an unsurveyed area (UNSARE).
* ``hazard``: a danger inside the water:
  - OBSTRN, WRECKS and UWTROC by their least depth (``least_depth_m``): VALSOU where it is
    charted; otherwise from WATLEV (1 partly submerged at high water, 2 always dry, 4 covers
    and uncovers, 5 awash, 6 subject to inundation, 7 floating: all dangerous, depth 0);
    otherwise, for EXPSOU 1 (the sounding lies within the surrounding depth range) or 3
    (deeper than it), or a wreck charted non-dangerous (CATWRK 1), the least depth of the
    depth areas round it; otherwise unknown, which is dangerous (S-52).
  - SLCONS (shoreline constructions: piers, breakwaters, walls), except one charted always
    under water (WATLEV 3) -- these carry no depth in S-57, so an always-submerged one is
    dangerous too unless the surrounding depth clears her;
  - PYLONS, PILPNT, OFSPLF, MORFAC, DYKCON, GATCON, DAMCON, CAUSWY: fixed structures;
  - BRIDGE, CBLOHD, PIPOHD, CONVYR, when an air draft is given: a vertical clearance
    (VERCLR, or VERCCL, the closed clearance of an opening bridge, whichever is less) below
    the air draft, or none charted (a span with no clearance is not one to pass under).
    Without an air draft, overhead objects are not judged (the CLI says so).
* ``water``: depth and dredged areas at least the safety depth.

Where cells overlap, every cell's features count: a point is as dangerous as the most
dangerous cell says. A point inside no skin-of-the-earth object of any cell is
``uncharted``, and the planner treats it as no water (it never sails blind).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from usv_guidance.charts.enc import ChartError, EncCells

LAND, SHALLOW, HAZARD, WATER, UNCHARTED = "land", "shallow", "hazard", "water", "uncharted"
SEVERITY = {LAND: 4, HAZARD: 3, SHALLOW: 2, UNCHARTED: 1, WATER: 0}

_DANGERS = ("OBSTRN", "WRECKS", "UWTROC")
_STRUCTURES = ("PYLONS", "PILPNT", "OFSPLF", "MORFAC", "DYKCON", "GATCON", "DAMCON", "CAUSWY")
_OVERHEAD = ("BRIDGE", "CBLOHD", "PIPOHD", "CONVYR")
_SKIN_LAND = ("LNDARE", "PONTON", "HULKES", "FLODOC")
_NAMES = {"OBSTRN": "obstruction", "WRECKS": "wreck", "UWTROC": "underwater rock", "SLCONS": "shoreline construction",
          "PYLONS": "bridge pylon", "PILPNT": "pile", "OFSPLF": "offshore platform", "MORFAC": "mooring facility",
          "DYKCON": "dyke", "GATCON": "gate", "DAMCON": "dam", "CAUSWY": "causeway", "BRIDGE": "bridge",
          "CBLOHD": "overhead cable", "PIPOHD": "overhead pipeline", "CONVYR": "conveyor", "LNDARE": "land area",
          "PONTON": "pontoon", "HULKES": "hulk", "FLODOC": "floating dock", "DEPARE": "depth area",
          "DRGARE": "dredged area", "UNSARE": "unsurveyed area"}
_WATLEV = {1: "partly submerged at high water", 2: "always dry", 4: "covers and uncovers", 5: "awash",
           6: "subject to inundation", 7: "floating"}

# the object classes read, and their attributes
LAYERS: dict[str, list[str]] = {
    "LNDARE": ["OBJNAM"], "PONTON": ["OBJNAM"], "HULKES": ["OBJNAM"], "FLODOC": ["OBJNAM"],
    "DEPARE": ["DRVAL1", "DRVAL2"], "DRGARE": ["DRVAL1", "DRVAL2", "OBJNAM"], "UNSARE": [],
    "OBSTRN": ["VALSOU", "WATLEV", "EXPSOU", "CATOBS", "OBJNAM"],
    "WRECKS": ["VALSOU", "WATLEV", "EXPSOU", "CATWRK", "OBJNAM"],
    "UWTROC": ["VALSOU", "WATLEV", "EXPSOU", "OBJNAM"],
    "SLCONS": ["WATLEV", "CATSLC", "OBJNAM"],
    **{k: ["OBJNAM", "WATLEV"] for k in _STRUCTURES},
    **{k: ["VERCLR", "VERCCL", "OBJNAM"] for k in _OVERHEAD},
    "M_COVR": ["CATCOV"],
}


def default_margin_m(speed_mps: float, turn_rate_deg_s: float, cell_size_m: float) -> float:
    """The water kept from a charted danger when none is given: her turning radius at speed
    (v / r: room to turn away from a shoal she is heading for), and never less than one grid
    cell (the raster's own resolution). A 2 m/s USV turning 15 deg/s keeps 8 m (10 m on a
    10 m grid); a 5 m/s ship turning 3 deg/s, 95 m. Derived from the vessel like every
    threshold of ``timing``, so one default serves a survey boat and a ship."""
    radius = speed_mps / math.radians(turn_rate_deg_s) if turn_rate_deg_s > 0 else math.inf
    return float(max(cell_size_m, min(radius, 1e6)))


@dataclass(frozen=True)
class ChartVessel:
    """What the chart is read for: ``draft_m`` (keel below the waterline), ``ukc_m`` (the
    under-keel clearance she keeps, default 0.5 m), ``air_draft_m`` (mast top above the
    waterline; None: overhead clearances are not judged)."""

    draft_m: float
    ukc_m: float = 0.5
    air_draft_m: float | None = None

    def __post_init__(self):
        for name in ("draft_m", "ukc_m") + (("air_draft_m",) if self.air_draft_m is not None else ()):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and 0 <= v <= 100):
                raise ChartError(f"must be a number of metres in [0, 100], not {v!r}", field=name)

    @property
    def safety_depth_m(self) -> float:
        """The least charted depth she may sail over: draft + under-keel clearance."""
        return self.draft_m + self.ukc_m


@dataclass
class ChartFeatures:
    """The features kept, as parallel arrays in lon/lat: geometry, class (``LAND`` ...),
    whether it is a skin-of-the-earth area (which tiles the charted sea without overlap),
    a short text, the least depth (NaN: none or unknown) and the S-57 class."""

    geoms: np.ndarray
    klass: np.ndarray
    skin: np.ndarray
    detail: np.ndarray
    depth_m: np.ndarray
    objl: np.ndarray
    cells: EncCells
    vessel: ChartVessel

    def __len__(self) -> int:
        return len(self.geoms)


def _num(v) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return math.nan
    return f


def _text(v) -> str:
    return v if isinstance(v, str) else ""


def _depth_text(lo: float, hi: float) -> str:
    if math.isnan(lo):
        return "depth unknown"
    return f"{lo:.1f}-{hi:.1f} m" if math.isfinite(hi) else f"{lo:.1f} m"


def least_depth_m(valsou: float, watlev: float, expsou: float, non_dangerous_wreck: bool,
                  surrounding_m: float) -> tuple[float, str]:
    """(least depth in metres or NaN if unknown, how it was found) of an obstruction, wreck or
    rock, as the module docstring says."""
    if math.isfinite(valsou):
        return valsou, f"{valsou:.1f} m"
    if watlev in _WATLEV:
        return 0.0, _WATLEV[int(watlev)]
    if expsou in (1.0, 3.0) or non_dangerous_wreck:
        if math.isfinite(surrounding_m):
            return surrounding_m, f"depth not charted, {surrounding_m:.1f} m about"
    return math.nan, "depth unknown"


def _surrounding_depth_m(geoms, areas, drval1) -> np.ndarray:
    """The least DRVAL1 of the depth areas each geometry touches (NaN where none or unknown)."""
    import shapely

    out = np.full(len(geoms), np.nan)
    if not len(geoms) or not len(areas):
        return out
    tree = shapely.STRtree(areas)
    gi, ai = tree.query(geoms, predicate="intersects")
    for g, a in zip(gi, ai):
        d = drval1[a]
        if math.isfinite(d) and not (d >= out[g]):
            out[g] = d
    return out


def chart_features(cells: EncCells, vessel: ChartVessel) -> ChartFeatures:
    """Apply the rules of this module to the cells read (``enc.read_cells`` with ``LAYERS``)."""
    import shapely

    safe = vessel.safety_depth_m
    rows: list[tuple] = []   # (geom, klass, skin, detail, depth, objl)

    def add(geom, klass, skin, detail, depth, objl):
        rows.append((geom, klass, skin, detail, depth, objl))

    polygonal = lambda g: shapely.get_type_id(g) in (3, 6)   # noqa: E731

    for name in _SKIN_LAND:
        lay = cells.layer(name)
        for g, nm in zip(lay.geoms, lay.attr("OBJNAM")):
            label = _NAMES[name] + (f" {_text(nm)}" if _text(nm) else "")
            add(g, LAND, bool(polygonal(g)), label, math.nan, name)
    areas, area_d1 = [], []
    for name in ("DEPARE", "DRGARE"):
        lay = cells.layer(name)
        for g, d1, d2 in zip(lay.geoms, lay.attr("DRVAL1"), lay.attr("DRVAL2")):
            if not polygonal(g):
                continue    # a depth area's edge as a line: the areas themselves are read
            d1, d2 = _num(d1), _num(d2)
            areas.append(g)
            area_d1.append(d1)
            text = f"{_NAMES[name]} {_depth_text(d1, d2)}"
            add(g, WATER if d1 >= safe else SHALLOW, True, text, d1, name)
    for g in cells.layer("UNSARE").geoms:
        if polygonal(g):
            add(g, SHALLOW, True, "unsurveyed area", math.nan, "UNSARE")
    areas_arr, d1_arr = np.array(areas, dtype=object), np.array(area_d1, dtype=float)

    for name in _DANGERS:
        lay = cells.layer(name)
        around = _surrounding_depth_m(lay.geoms, areas_arr, d1_arr)
        catwrk = lay.attr("CATWRK")
        for k, g in enumerate(lay.geoms):
            depth, how = least_depth_m(_num(lay.attr("VALSOU")[k]), _num(lay.attr("WATLEV")[k]),
                                       _num(lay.attr("EXPSOU")[k]), name == "WRECKS" and _num(catwrk[k]) == 1.0,
                                       around[k])
            if not depth >= safe:      # NaN (unknown) is dangerous
                add(g, HAZARD, False, f"{_NAMES[name]}, {how}", depth, name)
    lay = cells.layer("SLCONS")
    around = _surrounding_depth_m(lay.geoms, areas_arr, d1_arr)
    for k, g in enumerate(lay.geoms):
        if _num(lay.attr("WATLEV")[k]) == 3.0 and around[k] >= safe:
            continue
        add(g, HAZARD, False, _NAMES["SLCONS"], math.nan, "SLCONS")
    for name in _STRUCTURES:
        for g in cells.layer(name).geoms:
            add(g, HAZARD, False, _NAMES[name], math.nan, name)
    if vessel.air_draft_m is not None:
        for name in _OVERHEAD:
            lay = cells.layer(name)
            clr = np.fmin(lay.attr("VERCLR").astype(float), lay.attr("VERCCL").astype(float)) if len(lay) else []
            for g, c in zip(lay.geoms, clr):
                if not c >= vessel.air_draft_m:
                    how = f"{c:.1f} m clearance" if math.isfinite(c) else "no clearance charted"
                    add(g, HAZARD, False, f"{_NAMES[name]}, {how} (air draft {vessel.air_draft_m:g} m)", math.nan,
                        name)
    if not rows:
        raise ChartError("the cells hold no land, depth area or danger to chart", source=cells.describe())
    geoms, klass, skin, detail, depth, objl = (np.array(col, dtype=object) for col in zip(*rows))
    return ChartFeatures(geoms, klass.astype(str), skin.astype(bool), detail.astype(str), depth.astype(float),
                         objl.astype(str), cells, vessel)


def read_chart(paths, vessel: ChartVessel) -> ChartFeatures:
    """Read the cells ``paths`` and apply the rules for ``vessel``."""
    from usv_guidance.charts.enc import read_cells

    return chart_features(read_cells(paths, LAYERS), vessel)
