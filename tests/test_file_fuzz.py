"""File fuzz (issue 12): scenario, .plan, QGC WPL and NMEA files, each a valid file with parts
replaced by hostile values (NaN, infinities, huge and negative numbers, wrong types, deep
nesting, garbage). The CLI must exit 0 or 2 -- never a traceback -- and finish within a
bound (``SECONDS``, a guard against a run that never ends, not a speed goal); memory is
bounded by ``usv_guidance.limits``, checked before allocation."""

import json
import math
import signal
import tomllib
from contextlib import contextmanager

import pytest
from hypothesis import HealthCheck, example, given, settings, strategies as st

from usv_guidance.cli import main

pytestmark = pytest.mark.slow

SECONDS = 60

NASTY = st.one_of(
    st.sampled_from([math.nan, math.inf, -math.inf, 1e300, -1e300, 0, -1, 0.0, 1e-300, 2**31, 2**63, 10**30,
                     "", "x", "∞", True, None, [], {}, [1], [[[[[]]]]], [math.nan, math.nan], {"a": 1}]),
    st.integers(-2**40, 2**40),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
)

SCENARIO = {
    "name": "fuzz", "dt_s": 1.0, "max_time_s": 20.0, "safe_distance_m": 3.0,
    "grid": {"cell_size_m": 1.0, "width": 20, "height": 20, "obstacles": [[11, 12]],
             "obstacle_circles": [[5.0, 15.0, 1.5]], "obstacle_polygons": [[[14.0, 2.0], [17.0, 2.0], [15.0, 5.0]]]},
    "vessel": [{"name": "A", "start_m": [0.5, 0.5], "goal_m": [19.5, 19.5], "speed_mps": 1.0},
               {"name": "B", "start_m": [19.5, 0.5], "heading_deg": 315.0, "speed_kn": 2.0, "guidance": "straight"}],
}

PLAN = {
    "fileType": "Plan", "version": 1, "groundStation": "QGroundControl",
    "mission": {"version": 2, "firmwareType": 10, "vehicleType": 10, "cruiseSpeed": 2.0,
                "plannedHomePosition": [59.9, 10.7, 0],
                "items": [
                    {"type": "SimpleItem", "command": 16, "frame": 3, "params": [0, 0, 0, None, 59.901, 10.7, 0],
                     "autoContinue": True, "doJumpId": 1},
                    {"type": "SimpleItem", "command": 178, "frame": 2, "params": [1, 1.5, -1, 0, None, None, None],
                     "autoContinue": True, "doJumpId": 2},
                    {"type": "SimpleItem", "command": 16, "frame": 3, "params": [0, 0, 0, None, 59.902, 10.701, 0],
                     "autoContinue": True, "doJumpId": 3},
                    {"type": "SimpleItem", "command": 177, "frame": 2, "params": [1, 1, 0, 0, 0, 0, 0],
                     "autoContinue": True, "doJumpId": 4}]},
    "geoFence": {"version": 2,
                 "polygons": [{"inclusion": False, "version": 1,
                               "polygon": [[59.905, 10.702], [59.905, 10.704], [59.9053, 10.703]]}],
                 "circles": [{"circle": {"center": [59.897, 10.699], "radius": 20}, "inclusion": False, "version": 1}]},
    "rallyPoints": {"version": 2, "points": [[59.9, 10.7, 0]]},
}

WPL = [
    ["0", "1", "0", "16", "0", "0", "0", "0", "59.9", "10.7", "0", "1"],
    ["1", "0", "3", "16", "0", "0", "0", "0", "59.901", "10.7", "0", "1"],
    ["2", "0", "3", "178", "1", "1.5", "-1", "0", "0", "0", "0", "1"],
    ["3", "0", "3", "16", "0", "0", "0", "0", "59.902", "10.701", "0", "1"],
    ["4", "0", "3", "177", "1", "1", "0", "0", "0", "0", "0", "1"],
    ["5", "0", "3", "5004", "20", "0", "0", "0", "59.897", "10.699", "0", "1"],
]

NMEA = ["!AIVDM,1,1,,A,15M67FC000G?ufbE`FepT@3n00Sa,0*5C",
        "!AIVDM,2,1,3,B,55?MbV02;H;s<HtKR20EHE:0@T4@Dn2222222216L961O5Gf0NSQEp6ClRp8,0*1C",
        "!AIVDM,2,2,3,B,88888888880,2*25"]


@contextmanager
def bounded(seconds: int):
    def stop(*_):
        raise TimeoutError(f"still running after {seconds} s")
    old = signal.signal(signal.SIGALRM, stop)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def paths_of(tree, prefix=()):
    """Every path to a value in a nest of dicts and lists."""
    yield prefix
    if isinstance(tree, dict):
        for k, v in tree.items():
            yield from paths_of(v, prefix + (k,))
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            yield from paths_of(v, prefix + (i,))


def replaced(tree, path, value):
    tree = json.loads(json.dumps(tree))
    if not path:
        return value
    node = tree
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return tree


def mutations(base):
    paths = list(paths_of(base))
    return st.lists(st.tuples(st.sampled_from(paths), NASTY), min_size=1, max_size=3)


def mutate(base, edits):
    tree = base
    for path, value in edits:
        try:
            tree = replaced(tree, path, value)
        except (KeyError, IndexError, TypeError):   # an earlier edit removed this path
            pass
    return tree


def toml_text(tree) -> str | None:
    """``tree`` as TOML, or None where TOML cannot say it (None, non-string keys)."""
    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, int):
            return str(v)
        if isinstance(v, float):
            return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{" + ", ".join(f"{json.dumps(k)} = {value(x)}" for k, x in v.items()) + "}"
        raise TypeError(v)
    if not isinstance(tree, dict):
        return None
    try:
        text = "\n".join(f"{json.dumps(k)} = {value(v)}" for k, v in tree.items()) + "\n"
        tomllib.loads(text)
    except (TypeError, tomllib.TOMLDecodeError):
        return None
    return text


def cli_exits_cleanly(capsys, argv):
    with bounded(SECONDS):
        rc = main(argv)
    out = capsys.readouterr()
    assert rc in (0, 2), (rc, out.err[-500:])
    assert "Traceback" not in out.err
    if rc == 2:
        assert len(out.err.strip().splitlines()) == 1, out.err


FUZZ = settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


@FUZZ
@given(mutations(SCENARIO))
@example(edits=[(("grid", "cell_size_m"), 1.9967501631421885e-105)])   # a polygon edge of 10^105 cells
def test_fuzzed_scenario_files(tmp_path, capsys, edits):
    text = toml_text(mutate(SCENARIO, edits))
    if text is None:
        return
    path = tmp_path / "fuzz.toml"
    path.write_text(text)
    cli_exits_cleanly(capsys, ["simulate", str(path)])


@FUZZ
@given(mutations(PLAN))
def test_fuzzed_plan_files(tmp_path, capsys, edits):
    path = tmp_path / "fuzz.plan"
    path.write_text(json.dumps(mutate(PLAN, edits)))
    cli_exits_cleanly(capsys, ["mission", str(path)])


@FUZZ
@given(st.lists(st.tuples(st.integers(0, len(WPL) - 1), st.integers(0, 12),
                          st.one_of(st.sampled_from(["nan", "inf", "-inf", "1e300", "-1", "x", "", "5004", "177",
                                                     "5001", "2", "0"]), st.text(max_size=6))), min_size=1, max_size=4))
def test_fuzzed_wpl_files(tmp_path, capsys, edits):
    rows = [list(r) for r in WPL]
    for row, col, value in edits:
        if col < len(rows[row]):
            rows[row][col] = value
        else:
            rows[row].append(value)
    path = tmp_path / "fuzz.waypoints"
    path.write_text("QGC WPL 110\n" + "\n".join("\t".join(r) for r in rows) + "\n", encoding="utf-8")
    cli_exits_cleanly(capsys, ["mission", str(path)])


@FUZZ
@given(st.lists(st.tuples(st.integers(0, len(NMEA) - 1), st.integers(0, 90), st.characters()), max_size=6),
       st.binary(max_size=40))
def test_fuzzed_nmea_files(tmp_path, capsys, edits, junk):
    lines = list(NMEA)
    for k, at, ch in edits:
        s = lines[k]
        lines[k] = s[:at] + ch + s[at + 1:]
    path = tmp_path / "fuzz.nmea"
    path.write_bytes(("\n".join(lines) + "\n").encode("utf-8", "surrogatepass") + junk)
    cli_exits_cleanly(capsys, ["ais", str(path)])


@pytest.mark.parametrize("kind", ["toml", "plan"])
def test_the_unmutated_fuzz_seeds_are_good_files(tmp_path, capsys, kind):
    """The fuzz starts from files that work, so a refusal is the mutation's doing."""
    if kind == "toml":
        path = tmp_path / "seed.toml"
        path.write_text(toml_text(SCENARIO))
        assert main(["simulate", str(path)]) == 0
    else:
        path = tmp_path / "seed.plan"
        path.write_text(json.dumps(PLAN))
        assert main(["mission", str(path)]) == 0
