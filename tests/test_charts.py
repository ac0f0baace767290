"""S-57 charts: the rules on features of the real NOAA cell, point queries against a
brute-force shapely classification, the raster the planner sees, the CLI and bad cells."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pytest
import shapely
from pyogrio.raw import read

from usv_guidance.charts import ChartError, ChartVessel, read_chart
from usv_guidance.charts import raster
from usv_guidance.charts.enc import read_cells
from usv_guidance.charts.rules import LAYERS, chart_features, least_depth_m
from usv_guidance.charts.store import ChartStore
from usv_guidance.cli import main
from usv_guidance.geo import LocalFrame

ROOT = Path(__file__).resolve().parent.parent
CHARTS = ROOT.parent / "shared" / "testdata" / "charts"
NOAA = CHARTS / "US4MD81M" / "US4MD81M.000"
S58 = CHARTS / "S58" / "AA400002.000"
# in CI the shared test data must be there: a missing copy fails instead of skipping
pytestmark = pytest.mark.skipif(not CHARTS.exists() and not os.environ.get("CI"),
                                reason="../shared/testdata is not beside the checkout")

ANNAPOLIS = LocalFrame(38.97, -76.45)


_CELLS = {}


def noaa(vessel: ChartVessel) -> ChartStore:
    """The NOAA cell (read once per test session) for ``vessel``, in a frame at Annapolis."""
    if "noaa" not in _CELLS:
        _CELLS["noaa"] = read_cells([NOAA], LAYERS)
    return ChartStore(chart_features(_CELLS["noaa"], vessel), ANNAPOLIS)


@pytest.fixture(scope="module")
def store2():
    """The NOAA cell for a 2 m draft and no clearance (safety depth 2 m), air draft 20 m."""
    return noaa(ChartVessel(2.0, ukc_m=0.0, air_draft_m=20.0))


def raw_layer(name, *cols):
    meta, _, wkb, values = read(str(NOAA), layer=name)
    names = list(meta["fields"])
    return shapely.from_wkb(wkb), {c: values[names.index(c)] for c in cols}


# --- the rules, on features of the real cell -------------------------------------------------
def test_the_updates_are_applied_and_said():
    f = read_chart([NOAA], ChartVessel(2.0))
    assert f.cells.updates == ["3"] and f.cells.editions == ["31"]
    # update 1-3 add a wreck: 111 wrecks in the updated cell, 110 in the base alone
    assert len(f.cells.layer("WRECKS")) == 111


def test_greenbury_point_shoal_is_shallow_for_a_2_m_draft_and_water_for_none(store2):
    c = store2.classify_deg([38.9650], [-76.4700])[0]
    assert (c.klass, c.detail) == ("shallow", "depth area 0.0-1.8 m")
    dry = noaa(ChartVessel(0.0, ukc_m=0.0)).classify_deg([38.9650], [-76.4700])[0]
    assert dry.klass == "water"          # DRVAL1 0.0 >= a safety depth of 0


def test_the_clearance_counts_with_the_draft():
    # a depth area 1.8-3.6 m: water for 1.5 m + 0.3 m, shallow for 1.5 m + 0.5 m
    lat, lon = 38.9850, -76.4300
    assert noaa(ChartVessel(1.5, 0.3)).classify_deg([lat], [lon])[0].klass == "water"
    assert noaa(ChartVessel(1.5, 0.5)).classify_deg([lat], [lon])[0].klass == "shallow"


def _span(name):
    geoms, attrs = raw_layer("BRIDGE", "OBJNAM", "VERCLR")
    k = next(i for i, (n, v) in enumerate(zip(attrs["OBJNAM"], attrs["VERCLR"])) if n == name and v > 0)
    mid = shapely.line_interpolate_point(geoms[k], 0.5, normalized=True)
    return mid.y, mid.x, float(attrs["VERCLR"][k])


@pytest.mark.parametrize("span, clearance_m", [("Eastern Channel", 17.6), ("Chesapeake Channel", 55.4)])
def test_bay_bridge_spans_by_air_draft(span, clearance_m):
    lat, lon, verclr = _span(span)
    assert verclr == pytest.approx(clearance_m)
    low = noaa(ChartVessel(5.0, 0.5, clearance_m + 2.0)).classify_deg([lat], [lon])[0]
    assert low.klass == "hazard" and f"{clearance_m:.1f} m clearance" in low.detail
    fits = noaa(ChartVessel(5.0, 0.5, clearance_m - 2.0)).classify_deg([lat], [lon])[0]
    assert fits.klass != "hazard" or "bridge" not in fits.detail
    unjudged = noaa(ChartVessel(5.0, 0.5)).classify_deg([lat], [lon])[0]
    assert "bridge" not in unjudged.detail


def test_wrecks_by_their_sounding():
    geoms, attrs = raw_layer("WRECKS", "VALSOU")
    k = next(i for i, v in enumerate(attrs["VALSOU"]) if 3.0 < v < 20.0 and shapely.get_type_id(geoms[i]) == 0)
    v = float(attrs["VALSOU"][k])
    p = geoms[k]
    deep = noaa(ChartVessel(v - 1.0, 0.5))
    shoal = noaa(ChartVessel(v - 0.2, 0.5))
    assert not any("wreck" in c.detail for c in deep.classify_deg([p.y], [p.x]))
    c = shoal.classify_deg([p.y], [p.x])[0]
    assert c.klass in ("hazard", "land") and (c.klass == "land" or f"wreck, {v:.1f} m" == c.detail)


def test_an_awash_rock_is_a_hazard_even_to_a_dinghy():
    geoms, attrs = raw_layer("UWTROC", "WATLEV", "VALSOU")
    k = next(i for i, w in enumerate(attrs["WATLEV"]) if w == 5)
    c = noaa(ChartVessel(0.1, 0.0)).classify_deg([geoms[k].y], [geoms[k].x])[0]
    assert c.klass in ("hazard", "land")


def test_least_depth_rules():
    nan = math.nan
    assert least_depth_m(3.2, 3, nan, False, 10.0) == (3.2, "3.2 m")             # VALSOU wins
    assert least_depth_m(nan, 4, nan, False, 10.0)[0] == 0.0                       # covers and uncovers
    assert least_depth_m(nan, 3, 1, False, 7.5)[0] == 7.5                          # within the range around
    assert least_depth_m(nan, 3, 3, False, 7.5)[0] == 7.5                          # deeper than it
    assert least_depth_m(nan, nan, nan, True, 9.0)[0] == 9.0                       # non-dangerous wreck
    assert math.isnan(least_depth_m(nan, 3, 2, False, 7.5)[0])                     # shoaler: unknown
    assert math.isnan(least_depth_m(nan, 3, 1, False, nan)[0])                     # nothing around: unknown


def test_unknown_depth_is_dangerous():
    # an obstruction with no VALSOU, no drying WATLEV and EXPSOU 2 (shoaler than around) is a hazard
    f = read_chart([NOAA], ChartVessel(0.5, 0.0))
    geoms, attrs = raw_layer("OBSTRN", "VALSOU", "WATLEV", "EXPSOU")
    unknown = [i for i in range(len(geoms)) if math.isnan(attrs["VALSOU"][i]) and attrs["WATLEV"][i] == 3
               and attrs["EXPSOU"][i] not in (1, 3)]
    assert unknown
    kept = {shapely.to_wkb(g) for g, o in zip(f.geoms, f.objl) if o == "OBSTRN"}
    assert all(shapely.to_wkb(geoms[i]) in kept for i in unknown)


# --- queries against brute force ---------------------------------------------------------------
def _brute(lat, lon, safety_m):
    """land / shallow / water / uncharted by looping every skin-of-the-earth polygon of the raw cell."""
    layers = [(n, *raw_layer(n, *(["DRVAL1"] if n in ("DEPARE", "DRGARE") else [])))
              for n in ("LNDARE", "DEPARE", "DRGARE", "UNSARE")]
    polys = []
    for name, geoms, attrs in layers:
        for k, g in enumerate(geoms):
            if shapely.get_type_id(g) not in (3, 6):
                continue
            if name == "LNDARE":
                cls = "land"
            elif name == "UNSARE":
                cls = "shallow"
            else:
                d = attrs["DRVAL1"][k]
                cls = "water" if d >= safety_m else "shallow"
            polys.append((g, cls))
    rank = ["uncharted", "water", "shallow", "land"]
    best = np.zeros(len(lat), dtype=int)
    for g, cls in polys:             # every polygon against every point: no index
        best = np.where(shapely.contains_xy(g, lon, lat), np.maximum(best, rank.index(cls)), best)
    return [rank[b] for b in best], [shapely.boundary(g) for g, _ in polys]


@pytest.mark.slow
def test_2000_random_points_agree_with_brute_force(store2):
    rng = np.random.default_rng(27)
    lat = rng.uniform(38.37, 39.03, 4000)
    lon = rng.uniform(-76.58, -76.03, 4000)
    classes, edges = _brute(lat, lon, 2.0)
    # more than one cell (10 m) from any boundary, measured in the local frame
    e, n = ANNAPOLIS.geodetic2enu(lat, lon)
    pts = shapely.points(e, n)
    far = np.ones(len(lat), dtype=bool)
    for edge in edges:
        edge_m = shapely.transform(edge, lambda xy: np.column_stack(ANNAPOLIS.geodetic2enu(xy[:, 1], xy[:, 0])))
        far &= shapely.distance(pts, edge_m) > 10.0
    assert far.sum() >= 2000
    got = store2.classify_deg(lat[far], lon[far])
    want = np.array(classes)[far]
    assert [c.skin for c in got] == list(want)
    assert {"land", "shallow", "water"} <= set(want)
    # the printed class is the skin's unless a charted danger lies within the hazard radius
    for c, w in zip(got, want):
        assert c.klass == w or c.klass in ("hazard", "land")


# --- the raster -------------------------------------------------------------------------------
def test_the_raster_blocks_every_cell_the_query_says_is_no_water(store2):
    w = h = 300
    cell = 10.0
    origin = ANNAPOLIS.geodetic2enu(38.955, -76.47)
    occ = store2.rasterise(w, h, cell, origin)
    ix, iy = np.meshgrid(np.arange(w), np.arange(h), indexing="ij")
    rng = np.random.default_rng(5)
    pick = rng.choice(w * h, 6000, replace=False)
    ce = origin[0] + (ix.ravel()[pick] + 0.5) * cell
    cn = origin[1] + (iy.ravel()[pick] + 0.5) * cell
    got = store2.classify_m(ce, cn)
    blocked = occ.ravel()[pick]
    no_water = np.array([c.klass != "water" for c in got])
    assert no_water.any() and (~no_water).any()
    assert blocked[no_water].all()
    # a water centre farther than a cell diagonal from every feature that is no water is free
    blocking = store2.geoms_m[store2.blocks]
    near = shapely.STRtree(blocking).query(shapely.points(ce, cn), predicate="dwithin", distance=cell * 1.5)
    close = np.zeros(len(pick), dtype=bool)
    close[near[0]] = True
    assert not blocked[~no_water & ~close].any()


def test_the_raster_kernels_compiled_and_plain_agree_and_match_shapely():
    rng = np.random.default_rng(3)
    for _ in range(20):
        shell = shapely.Polygon(rng.uniform(0, 40, (12, 2))).buffer(0)
        hole = shapely.Point(rng.uniform(10, 30, 2)).buffer(rng.uniform(1, 5))
        poly = shapely.difference(shell, hole)
        if poly.is_empty:
            continue
        from usv_guidance.charts.store import _polygon_arrays

        x, y, rs, pr, rings = _polygon_arrays(np.array([poly]))
        a = np.zeros((40, 40), bool)
        b = np.zeros((40, 40), bool)
        raster.fill_polygons(a, x, y, rs, pr)
        raster.fill_polygons.py_func(b, x, y, rs, pr)
        assert (a == b).all()
        ix, iy = np.meshgrid(np.arange(40) + 0.5, np.arange(40) + 0.5, indexing="ij")
        inside = shapely.contains_xy(poly, ix, iy)
        on_edge = shapely.distance(shapely.boundary(poly), shapely.points(ix, iy)) < 1e-9
        assert (a == inside)[~on_edge].all()
        # every cell the edges touch, and no other
        c = np.zeros((40, 40), bool)
        d = np.zeros((40, 40), bool)
        raster.mark_paths(c, x, y, rs)
        raster.mark_paths.py_func(d, x, y, rs)
        assert (c == d).all()
        boxes = shapely.box(ix - 0.5, iy - 0.5, ix + 0.5, iy + 0.5)
        touched = shapely.intersects(boxes, shapely.boundary(poly))
        assert (c == touched).all()


def test_a_window_off_the_chart_is_all_blocked(store2):
    far = ANNAPOLIS.geodetic2enu(38.0, -75.0)
    assert store2.rasterise(20, 20, 10.0, far).all()


# --- the CLI and bad cells ----------------------------------------------------------------------
def test_chart_query_prints_one_line_per_point_in_order(capsys, tmp_path):
    q = tmp_path / "q.csv"
    q.write_text("# lat,lon\n38.9782,-76.4822\n38.95,-76.40\n")
    assert main(["chart", str(NOAA), "--draft-m", "2", "--query", "38.9650,-76.4700", "--query-file", str(q)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines == ["38.965000,-76.470000 shallow depth area 0.0-1.8 m",
                     "38.978200,-76.482200 land land area",
                     "38.950000,-76.400000 water depth area 10.9-18.2 m"]


def test_chart_plot_is_written(tmp_path, capsys):
    out = tmp_path / "c.png"
    assert main(["chart", str(S58), "--draft-m", "5", "--plot", str(out)]) == 0
    assert out.stat().st_size > 20_000


def _one_line_exit_2(capsys, argv, *fragments):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("usv-guidance: error:"), err
    for f in fragments:
        assert f in err[0], err[0]


def test_bad_cells_get_one_line(capsys, tmp_path):
    data = NOAA.read_bytes()
    (tmp_path / "TRUNC.000").write_bytes(data[: len(data) // 2])
    (tmp_path / "NOTS57.000").write_text("hello\n")
    (tmp_path / "NOBASE.001").write_bytes((NOAA.parent / "US4MD81M.001").read_bytes())
    (tmp_path / "cell.txt").write_text("x")
    cases = [(tmp_path / "missing.000", "file not found"),
             (tmp_path / "NOTS57.000", "not an S-57 cell"),
             (tmp_path / "TRUNC.000", "truncated"),
             (tmp_path / "NOBASE.001", "base cell NOBASE.000 is not beside it"),
             (tmp_path / "cell.txt", "must end in .000")]
    for path, says in cases:
        _one_line_exit_2(capsys, ["chart", str(path), "--draft-m", "2"], str(path), says)
    with pytest.raises(ChartError):
        read_chart([tmp_path / "TRUNC.000"], ChartVessel(2.0))


def test_bad_query_arguments_get_one_line(capsys, tmp_path):
    bad = tmp_path / "q.csv"
    bad.write_text("38.9,-76.4\nnorth,west\n")
    _one_line_exit_2(capsys, ["chart", str(NOAA), "--draft-m", "2", "--query-file", str(bad)], "line 2")
    _one_line_exit_2(capsys, ["chart", str(NOAA), "--draft-m", "2", "--query", "95,0"], "--query")
    _one_line_exit_2(capsys, ["chart", str(NOAA), "--draft-m", "-1"], "draft_m")
    _one_line_exit_2(capsys, ["chart", str(NOAA), "--draft-m", "2", "--plot", str(tmp_path / "x.png"),
                              "--bbox", "39,-76,38,-75"], "--bbox")


@pytest.mark.parametrize("layer, detail", [("PILPNT", "pile"), ("OFSPLF", "offshore platform"),
                                           ("MORFAC", "mooring facility"), ("SLCONS", "shoreline construction")])
def test_fixed_structures_are_hazards_at_any_draft(layer, detail):
    """Piles, platforms, dolphins and shoreline constructions of the real cell: hazards for a boat
    drawing 0.1 m (their points and lines have no depth to clear), within the hazard radius."""
    store = noaa(ChartVessel(0.1, 0.0))
    geoms, _ = raw_layer(layer)
    picks = [g for g in geoms if shapely.get_type_id(g) in (0, 1)][:5]
    assert picks
    for g in picks:
        p = shapely.line_interpolate_point(g, 0.5, normalized=True) if shapely.get_type_id(g) == 1 else g
        c = store.classify_deg([p.y], [p.x])[0]
        assert c.klass == "land" or (c.klass == "hazard" and c.detail == detail), (layer, c)


def test_overhead_cables_by_their_charted_clearance():
    geoms, attrs = raw_layer("CBLOHD", "VERCLR")
    k = next(i for i, v in enumerate(attrs["VERCLR"]) if v > 5.0)
    v = float(attrs["VERCLR"][k])
    mid = shapely.line_interpolate_point(geoms[k], 0.5, normalized=True)
    under = noaa(ChartVessel(0.5, 0.5, v - 1.0)).classify_deg([mid.y], [mid.x])[0]
    over = noaa(ChartVessel(0.5, 0.5, v + 1.0)).classify_deg([mid.y], [mid.x])[0]
    assert "overhead cable" not in under.detail
    assert over.klass in ("hazard", "land") and (over.klass == "land" or f"overhead cable, {v:.1f} m clearance" in
                                                 over.detail)


def test_a_land_area_is_land_and_its_islets_too():
    store = noaa(ChartVessel(0.5))
    geoms, attrs = raw_layer("LNDARE", "OBJNAM")
    inside = [shapely.point_on_surface(g) for g in geoms if shapely.get_type_id(g) == 3][:20]
    assert all(c.klass == "land" for c in store.classify_deg([p.y for p in inside], [p.x for p in inside]))
    islets = [g for g in geoms if shapely.get_type_id(g) == 0][:10]      # LNDARE points: islets too small to draw
    assert islets and all(c.klass == "land" for c in store.classify_deg([p.y for p in islets], [p.x for p in islets]))
