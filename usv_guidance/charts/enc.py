"""Reading IHO S-57 Electronic Navigational Chart cells (pyogrio, GDAL's S57 driver).

A cell is its base file ``NAME.000``; GDAL applies the update files beside it
(``NAME.001``, ``NAME.002``, ...) in order when it opens the base (the driver's default,
``UPDATES=APPLY``), so a cell is always read at its latest update. Only the object classes
the chart rules use (``rules.LAYERS``) are read: geometry (WGS 84 lon/lat) and the
attributes of each class.

Every way a file can be wrong ends in one ``ChartError`` naming the file: not there, not an
S-57 cell, truncated (GDAL: "Data record is short"), or an update file given without its
base cell.
"""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from usv_guidance.errors import UsvGuidanceError


class ChartError(UsvGuidanceError):
    """A chart cell cannot be read or does not fit the task (no overlap, no water)."""


@dataclass
class Layer:
    """One object class of one or more cells: shapely geometries (lon, lat) and attributes,
    one array per attribute, aligned with ``geoms``; a missing number is NaN."""

    geoms: np.ndarray
    attrs: dict[str, np.ndarray] = field(default_factory=dict)

    def attr(self, name: str) -> np.ndarray:
        """The attribute as float64 (NaN where not given) or, for text, as objects (None)."""
        a = self.attrs.get(name)
        if a is None:
            return np.full(len(self.geoms), np.nan)
        return a

    def __len__(self) -> int:
        return len(self.geoms)


@dataclass
class EncCells:
    """The cells read: their names, edition and update numbers, and their layers merged."""

    names: list[str]
    editions: list[str]
    updates: list[str]
    layers: dict[str, Layer]

    def layer(self, name: str) -> Layer:
        got = self.layers.get(name)
        return got if got is not None else Layer(np.empty(0, dtype=object))

    def describe(self) -> str:
        return ", ".join(f"{n} (edition {e}, update {u})" for n, e, u in zip(self.names, self.editions, self.updates))


_UPDATE = re.compile(r"\.(\d{3})$")


def _base_of(path: Path) -> Path:
    """The base cell a user means: ``X.000`` itself, or ``X.000`` for an update ``X.00N``
    (which must be there)."""
    m = _UPDATE.search(path.name)
    if m is None:
        raise ChartError("not an S-57 cell: its name must end in .000 (the base cell) or .001, .002, ... (updates)",
                         source=str(path))
    if m.group(1) == "000":
        return path
    base = path.with_name(path.name[: m.start()] + ".000")
    if not base.exists():
        raise ChartError(f"is an update file and its base cell {base.name} is not beside it: an update "
                         "applies to its base cell, which must be read with it", source=str(path))
    return base


def _read_layer(path: Path, name: str, columns: list[str]):
    import shapely
    from pyogrio.raw import read

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")     # GDAL's notes on unknown attributes of the S-57 catalogue
        meta, _, wkb, values = read(str(path), layer=name)
    geoms = shapely.from_wkb(wkb)
    names = list(meta["fields"])
    attrs = {}
    for col in columns:
        if col not in names:
            continue
        raw = values[names.index(col)]
        if raw.dtype.kind in "iuf":
            attrs[col] = raw.astype(float)
        else:
            attrs[col] = raw.astype(object)
    keep = ~shapely.is_missing(geoms)
    return Layer(geoms[keep], {k: v[keep] for k, v in attrs.items()})


def read_cells(paths, layers: dict[str, list[str]]) -> EncCells:
    """Read the S-57 cells ``paths`` (base cells ``.000``; an update names its base), taking
    the object classes in ``layers`` (class name -> attribute names). Several cells are
    merged layer by layer; a cell given twice is read once."""
    import pyogrio
    from pyogrio.errors import DataSourceError

    if not paths:
        raise ChartError("no chart cell given")
    bases: list[Path] = []
    for p in paths:
        p = Path(p)
        if not p.exists():
            raise ChartError("file not found", source=str(p))
        if p.is_dir():
            raise ChartError("is a folder: give the cell's .000 file", source=str(p))
        base = _base_of(p).resolve()
        if base not in bases:
            bases.append(base)
    names, editions, updates = [], [], []
    merged: dict[str, list[Layer]] = {}
    for base in bases:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                present = {str(n) for n, _ in pyogrio.list_layers(str(base))}
                info = pyogrio.read_info(str(base), layer="DSID")
        except DataSourceError as exc:
            text = str(exc).split(";")[0].replace(str(base), "").strip(" :'")
            if "short" in text or "truncat" in text.lower():
                text = f"truncated or damaged cell ({text})"
            elif "not recognized" in text:
                text = "not an S-57 cell (GDAL does not recognise the file)"
            raise ChartError(text, source=str(base)) from None
        if info.get("driver") != "S57" or "DSID" not in present:
            raise ChartError(f"not an S-57 cell (GDAL reads it as {info.get('driver')})", source=str(base))
        try:
            from pyogrio.raw import read

            meta, _, _, values = read(str(base), layer="DSID", read_geometry=False)
            dsid = {k: v[0] for k, v in zip(meta["fields"], values)}
            for name, cols in layers.items():
                if name in present:
                    merged.setdefault(name, []).append(_read_layer(base, name, cols))
        except DataSourceError as exc:
            raise ChartError(f"truncated or damaged cell ({str(exc).strip()})", source=str(base)) from None
        names.append(str(dsid.get("DSID_DSNM") or base.name))
        editions.append(str(dsid.get("DSID_EDTN", "?")))
        updates.append(str(dsid.get("DSID_UPDN", "?")))
    out = {}
    for name, parts in merged.items():
        geoms = np.concatenate([p.geoms for p in parts])
        keys = {k for p in parts for k in p.attrs}
        attrs = {k: np.concatenate([p.attr(k) if k in p.attrs else np.full(len(p), np.nan) for p in parts])
                 for k in keys}
        out[name] = Layer(geoms, attrs)
    return EncCells(names, editions, updates, out)
