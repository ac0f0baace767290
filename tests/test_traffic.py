"""Traffic: the other vessels as arrays. A target made from the arrays equals the one they were
made from, the range screen agrees with a loop over math.hypot, and a passage sails the same
moves whether the planner is given arrays or a tuple of targets."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from usv_guidance.eval.imazu import imazu_scenarios
from usv_guidance.eval.scales import SCALES
from usv_guidance.messages import Target
from usv_guidance.scenario import parse_scenario
from usv_guidance.sim import world
from usv_guidance.traffic import Traffic


def test_a_target_from_the_arrays_is_the_target():
    targets = [Target("A", 10.5, -3.25, 271.0, 4.0, 211000001, 12.0), Target("B", -1e4, 7.0, 0.0, 0.0),
               Target("C", 0.1, 0.2, 359.9, 11.5, None, 0.0)]
    made = Traffic([t.target_id for t in targets], [t.east_m for t in targets], [t.north_m for t in targets],
                   [t.cog_deg for t in targets], [t.sog_mps for t in targets], [t.radius_m for t in targets],
                   [t.mmsi for t in targets])
    assert list(made) == targets and made[-1] == targets[-1] and len(made) == 3
    assert list(made[1:]) == targets[1:] and list(made.without(1)) == [targets[0], targets[2]]
    assert made[0] is made[0]   # made once
    of = Traffic.of(targets)
    assert all(a is b for a, b in zip(of, targets)) and Traffic.of(of) is of   # its own objects, not copies
    assert of.east_m.dtype == np.float64 and of.radius_m.tolist() == [12.0, 0.0, 0.0]
    assert not Traffic.of([]) and list(Traffic.of(())) == []
    # taking every target in order is the same traffic; any other choice is a new one, in its order
    assert made.take([0, 1, 2]) is made and made.take(np.arange(3)) is made
    assert list(made.take([2, 1, 0])) == targets[::-1] and list(made.take([0, 2])) == [targets[0], targets[2]]
    assert list(made.take([1, 1])) == [targets[1]] * 2 and list(made.take([])) == [] and not made.take([])


def test_without_one_is_the_others_in_order():
    """``without`` (by slices) is ``take`` of every other index, for each vessel: its columns and
    its Targets (those already made are shared); an index that is no vessel leaves them all."""
    rng = np.random.default_rng(4)
    for n in (1, 2, 3, 7):
        made = Traffic([f"T{i}" for i in range(n)], rng.normal(size=n), rng.normal(size=n), rng.uniform(0, 360, n),
                       rng.uniform(0, 5, n), rng.uniform(0, 20, n),
                       [211000000 + i if i % 2 else None for i in range(n)])
        for i in range(n):
            others = [j for j in range(n) if j != i]
            took, wo = made.take(others), made.without(i)
            assert wo.ids == took.ids and wo.mmsi == took.mmsi and len(wo) == n - 1
            for col in ("east_m", "north_m", "cog_deg", "sog_mps", "radius_m"):
                assert getattr(wo, col).tolist() == getattr(took, col).tolist()
            assert list(wo) == [made[j] for j in others]
            assert all(a is made[j] for a, j in zip(made.without(i), others))   # those made already: shared
        assert made.without(n) is made and made.without(-1) is made
    assert not Traffic(["A"], [0.0], [0.0], [0.0], [0.0]).without(0)


def test_columns_of_the_wrong_length_are_refused():
    with pytest.raises(ValueError, match="north_m has 1 values for 2 targets"):
        Traffic(["A", "B"], [0.0, 1.0], [0.0], [0.0, 0.0], [1.0, 1.0])
    with pytest.raises(ValueError, match="mmsi has 1 entries for 2 targets"):
        Traffic(["A", "B"], [0.0, 1.0], [0.0, 1.0], [0.0, 0.0], [1.0, 1.0], None, [1])


finite = st.floats(-1e5, 1e5, allow_nan=False)
odd = st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, 1e300])


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.one_of(finite, odd), st.one_of(finite, odd), st.one_of(finite, odd)), max_size=30),
       finite, finite)
def test_the_range_screen_is_the_hypot_loop(rows, e0, n0):
    tr = Traffic([str(i) for i in range(len(rows))], [r[0] for r in rows], [r[1] for r in rows],
                 [0.0] * len(rows), [0.0] * len(rows))
    reach = np.array([abs(r[2]) if r[2] == r[2] else r[2] for r in rows], dtype=float)
    loop = [i for i, t in enumerate(tr) if math.hypot(t.east_m - e0, t.north_m - n0) < reach[i]]
    assert tr.within(e0, n0, reach) == loop
    # on the boundary: a target exactly at the reach is not inside it
    on = Traffic(["x"], [e0 + 3.0], [n0 + 4.0], [0.0], [0.0])
    r = math.hypot(on.east_m[0] - e0, on.north_m[0] - n0)
    assert on.within(e0, n0, r) == [] and on.within(e0, n0, math.nextafter(r, math.inf)) == [0]


class TupleTraffic:
    """What the simulator gave the planners before: a tuple of Targets, made every step (the
    simulator itself still reads the step's start positions from it)."""

    def __init__(self, ids, east, north, cog, sog, radius, mmsi):
        self.targets = [Target(i, e, n, c, s, m) for i, e, n, c, s, m in zip(ids, east, north, cog, sog, mmsi)]
        self.east_m, self.north_m = np.array(east, dtype=float), np.array(north, dtype=float)

    def without(self, index):
        return tuple(t for j, t in enumerate(self.targets) if j != index)


@pytest.mark.parametrize("case", [0, 12, 20])
def test_a_passage_is_the_same_with_arrays_or_a_tuple(case, monkeypatch):
    spec = imazu_scenarios(SCALES["usv"])[case]
    arrays = world.simulate(parse_scenario(spec, source=spec["name"]))
    monkeypatch.setattr(world, "Traffic", TupleTraffic)
    objects = world.simulate(parse_scenario(spec, source=spec["name"]))
    assert [v.track for v in arrays.vessels] == [v.track for v in objects.vessels]
    assert [v.encounters for v in arrays.vessels] == [v.encounters for v in objects.vessels]
    assert any(v.encounters for v in arrays.vessels)   # the screening let some through
