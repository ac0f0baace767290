"""Every compiled kernel against the same source run as Python (its ``py_func``): bit-identical
results on random inputs (ties, NaN, long horizons that make the pairwise summation split),
so a decision never depends on whether numba compiled the loop; and where a kernel follows
one of NumPy's rules for one value (argmin's ties, linspace), against NumPy itself."""

import types
from contextlib import contextmanager

import numpy as np
import pytest

from usv_guidance import kernels
from usv_guidance.warm import warm


def same(a, b) -> bool:
    """Equal bit for bit (NaN where NaN, and the sign of zero)."""
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape or a.dtype != b.dtype:
        return False
    if a.dtype.kind != "f":
        return bool(np.array_equal(a, b))
    # a NaN's sign bit means nothing (no comparison sees it; the C library and NumPy set it differently)
    number = ~np.isnan(a)
    return bool(np.array_equal(a, b, equal_nan=True) and np.array_equal(np.signbit(a[number]), np.signbit(b[number])))


@contextmanager
def uncompiled():
    """The kernels' own Python source (``py_func``) behind the typed doors of ``kernels``."""
    jit = kernels._compiled()
    kernels._jit = types.SimpleNamespace(**{k: getattr(v, "py_func", v) for k, v in vars(jit).items()})
    try:
        yield
    finally:
        kernels._jit = jit


@contextmanager
def compiled_or_not(flag: bool):
    if flag:
        with uncompiled():
            yield
    else:
        yield


def both(fn, *args):
    with uncompiled():
        ref = fn(*args)
    fast = fn(*args)
    return ref, fast


def agree(a, b, max_ulp: int = 4) -> bool:
    """``same``, except that floats may differ in their last bits: the compiled kernels take a
    range with the C library's hypot, the Python source with Python's own (``math.hypot``,
    correctly rounded since 3.10); each is within 1 ulp of the true range, so the two within
    2, and a few roundings on top of that (a difference, a sum) leave them within 4 -- of
    the largest value in play: a range less a hull radius keeps the range's absolute error."""
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype.kind != "f" or same(a, b):
        return same(a, b)
    if a.shape != b.shape or not np.array_equal(np.isnan(a), np.isnan(b)):
        return False
    number = ~np.isnan(a)
    x, y = a[number], b[number]
    exact = np.isinf(x) | (x == 0.0)
    if not np.array_equal(x[exact], y[exact]):
        return False
    scale = np.abs(np.concatenate([x[~np.isinf(x)], y[~np.isinf(y)]])).max(initial=0.0)
    return bool((np.abs(x[~exact] - y[~exact]) <= max_ulp * np.spacing(scale)).all())


def tracks(rng, c, n, k, spread=60.0):
    east = np.cumsum(rng.normal(0, 5, (c, k)), axis=1) + rng.uniform(-spread, spread, (c, 1))
    north = np.cumsum(rng.normal(0, 5, (c, k)), axis=1) + rng.uniform(-spread, spread, (c, 1))
    pe = np.cumsum(rng.normal(0, 5, (n, k)), axis=1) + rng.uniform(-spread, spread, (n, 1))
    pn = np.cumsum(rng.normal(0, 5, (n, k)), axis=1) + rng.uniform(-spread, spread, (n, 1))
    return east, north, pe, pn


def way_back_case(rng, c=40, n=6, k_pred=30):
    """A random way-back question: C candidates fanned out from near the origin for a goal 400 m
    north, N vessels about, some met (with every rule flag), some lying stopped."""
    head = rng.uniform(0, 360, c)
    speed = rng.uniform(0, 6, c)
    run = np.linspace(0, 1, k_pred)
    pe = rng.normal(0, 40, (c, 1)) + np.sin(np.radians(head))[:, None] * speed[:, None] * 60 * run
    pn = rng.normal(0, 40, (c, 1)) + np.cos(np.radians(head))[:, None] * speed[:, None] * 60 * run
    goal = (rng.uniform(-50, 50), 400.0)
    pe[:3, -1], pn[:3, -1] = goal[0], goal[1]                       # three end at the goal
    head[3:6], pe[3:6, -1], pn[3:6, -1] = 180.0, goal[0], goal[1] - 300.0   # three sail away from it: a reversal
    tcpa = rng.uniform(-30, 200, (c, n))
    te, tn = rng.uniform(-300, 300, n), rng.uniform(-100, 500, n)
    cog, sog = rng.uniform(0, 360, n), rng.uniform(0, 5, n)
    radius = rng.uniform(0, 15, n)
    lying = rng.uniform(0, 1, n) < 0.2
    index = rng.choice(n, size=int(rng.integers(1, n + 1)), replace=False)
    m_n = len(index)
    beam, no_port = rng.uniform(0, 1, m_n) < 0.5, rng.uniform(0, 1, m_n) < 0.7
    ref = rng.uniform(0, 360, m_n)
    return (np.arange(c), index, head, speed, pe, pn, tcpa, goal[0], goal[1], te, tn, cog, sog, radius, lying, beam,
            no_port, ref)


def way_back_packed(args, rest):
    """``way_back_case``'s question as ``kernels.way_back_waits`` takes it: rows, and the inputs."""
    rows, index, head, speed, pe, pn, tcpa, gx, gy, te, tn, cog, sog, radius, lying, beam, no_port, ref = args
    waits, h, m, cruise, turn_rate, accel, k, port_tol, range_clear, cpa_clear = rest
    return rows, kernels.way_back_inputs((index, beam, no_port, ref), (head, speed, pe, pn, tcpa),
                                         (te, tn, cog, sog, radius, lying), waits, (gx, gy),
                                         (h, m, cruise, turn_rate, accel, port_tol, range_clear, cpa_clear, k))


@pytest.mark.parametrize("seed", range(12))
def test_way_back_waits_is_bit_identical(seed):
    from usv_guidance.behaviours.way_back import WAITS

    rng = np.random.default_rng(300 + seed)
    seen = set()
    for case in range(25):
        args = list(way_back_case(rng))
        safe_m = float(rng.choice([20.0, 60.0, 150.0]))
        if case == 0:
            args[9][0] = np.nan                                    # a NaN position: no wait clears her
        if case == 1:
            args[0] = args[0][::3].copy()                          # some rows only
        rest = (np.asarray(WAITS), 60.0, safe_m, 5.0, 6.0, 0.2, 60, 5.0, 1.2 * safe_m, 1.1 * safe_m)
        ref, fast = both(kernels.way_back_waits, *way_back_packed(args, rest))
        assert agree(ref, fast)
        seen.update(ref.tolist())
        if case != 1:
            assert (ref[:3] == 0.0).all()                          # at the goal: nothing left to do
    # the cases reach the first wait, later ones and none at all
    assert {0.0, WAITS[-1]} <= seen and len(seen) >= 5


@pytest.mark.parametrize("n", [0, 1, 5, 8, 9, 17, 130, 300])
def test_collision_cost_is_bit_identical(n):
    from usv_guidance.behaviours.collision_risk import CollisionRisk as safety

    rng = np.random.default_rng(400 + n)
    c, m = 33, 50.0
    cpa = rng.uniform(-10, 2 * m, (c, n))
    cpa[:, : n // 3] = rng.choice([0.0, m / 3.0, m, 1.1 * m, 1.25 * m], (c, n // 3))   # on every band's edge
    tcpa = rng.uniform(-60, 300, (c, n))
    tcpa[0, :] = 0.0
    rng_m = rng.uniform(0, 3 * m, n)
    rng_m[: n // 4] = m                                            # at the safe distance now
    w = rng.choice([0.0, 1.0, 2.0], (c, n))
    intrusion = rng.uniform(0, 1, (c, n)) * (rng.uniform(0, 1, (c, n)) < 0.3)
    if n:
        cpa[1, 0], tcpa[2, 0], rng_m[-1], intrusion[3, 0] = np.nan, np.nan, np.nan, np.nan
    weights = (safety.W_RISK, safety.W_NEAR, safety.W_UNDER, safety.W_COLLISION, safety.W_DEPTH, safety.W_INTRUSION)
    for inside in (None, intrusion):
        ref, fast = both(kernels.collision_cost, cpa, tcpa, rng_m, w, inside, 240.0, m, (1.25, 1.1), weights)
        assert agree(ref, fast) and ref.shape == (c,)
        if n:
            assert np.isnan(ref[1]) and np.isfinite(ref[4:]).all() and (ref[4:] > 0).any()


@pytest.mark.parametrize("capped", [False, True])
@pytest.mark.parametrize("safe_m", [0.0, 80.0])
def test_candidates_approach_is_bit_identical(capped, safe_m):
    """The closed-form prediction, compiled and as Python: a target lying stopped, one opening
    fast (at her closest now), a NaN target, reversals, stops and caps."""
    rng = np.random.default_rng(500 + 2 * capped + (safe_m > 0))
    for case in range(10):
        c, n = int(rng.integers(1, 40)), 7
        head, v0 = float(rng.uniform(0, 360)), float(rng.choice([0.0, 1.5, 6.0]))
        heads = rng.uniform(-200, 560, c)
        heads[0] = head + 180.0
        speeds = rng.uniform(0, 8, c)
        cap = rng.uniform(0, 300, c) if capped else np.full(c, np.inf)
        te, tn = rng.uniform(-300, 300, n), rng.uniform(-300, 300, n)
        cog, sog, radius = rng.uniform(0, 360, n), rng.uniform(0, 6, n), rng.uniform(0, 20, n)
        sog[0] = 0.0                                          # lying stopped
        te[1], tn[1], cog[1], sog[1] = 500.0, 0.0, 90.0, 60.0  # opening fast: at her closest now
        tn[2] = np.nan                                        # a NaN target
        args = ((0.0, 0.0, head, v0), heads, speeds, cap, (float(rng.uniform(1, 20)), float(rng.uniform(0.05, 1))),
                float(rng.uniform(30, 600)), (te, tn, cog, sog, radius), safe_m)
        ref, fast = both(kernels.candidates_approach, *args)
        assert (ref[4] is None) == (fast[4] is None) == (safe_m == 0.0)
        for r, f in zip(ref, fast):
            if r is not None:
                assert agree(r, f)
        assert (ref[1][:, 1] == 0.0).all() and np.isnan(ref[0][:, 2]).all()


@pytest.mark.parametrize("capped", [False, True])
def test_candidate_tracks_is_bit_identical(capped):
    rng = np.random.default_rng(600 + capped)
    for case in range(20):
        c = int(rng.integers(1, 60))
        head = float(rng.uniform(-30, 400))
        headings = rng.uniform(-200, 560, c)
        headings[0] = head + 180.0                               # an exact reversal: to starboard
        headings[-1] = head - 180.0 + 1e-7                       # within the reversal tolerance
        speeds = rng.uniform(0, 8, c)
        cap = np.full(c, np.inf)
        cap[: c // 2] = rng.choice([np.nan, -np.inf], c // 2)    # not finite: no cap (np.isfinite's test)
        if capped:
            cap = rng.uniform(0, 300, c)
            cap[rng.uniform(0, 1, c) < 0.3] = np.inf
        args = (float(rng.uniform(-1e3, 1e3)), float(rng.uniform(-1e3, 1e3)), head, float(rng.uniform(0, 6)), headings,
                speeds, cap, float(rng.uniform(1, 20)), float(rng.uniform(0.05, 1)), float(rng.uniform(30, 600)),
                int(rng.integers(1, 300)))
        ref, fast = both(kernels.candidate_tracks, *args)
        for r, f in zip(ref, fast):
            assert agree(r, f)


@pytest.mark.parametrize("planned", [False, True])
@pytest.mark.parametrize("t_stop_s", [np.inf, 90.0])
def test_encounter_screen_is_bit_identical(planned, t_stop_s):
    rng = np.random.default_rng(700 + planned)
    for case in range(30):
        n = int(rng.integers(1, 40))
        te, tn = rng.uniform(-3000, 3000, n), rng.uniform(-3000, 3000, n)
        cog, sog, radius = rng.uniform(0, 360, n), rng.uniform(0, 12, n), rng.uniform(0, 50, n)
        if case == 0:
            te[0], sog[1] = np.nan, np.nan
        head, p_head = rng.uniform(0, 360, 2)
        v, pv = rng.uniform(0, 8, 2)
        ove, ovn = v * np.sin(np.radians(head)), v * np.cos(np.radians(head))
        if n > 2:   # one keeping station close by: tcpa exactly 0, not ahead
            te[2], tn[2], cog[2], sog[2] = 40.0, 30.0, head, v
        pve, pvn = pv * np.sin(np.radians(p_head)), pv * np.cos(np.radians(p_head))
        args = ((te, tn, cog, sog, radius), (0.0, 0.0, ove, ovn, t_stop_s, v),
                (pve, pvn, t_stop_s, pv) if planned else None, float(rng.choice([100.0, 500.0, 926.0])), 600.0)
        ref, fast = both(kernels.encounter_screen, *args)
        for r, f in zip(ref, fast):
            assert agree(r, f)
        assert planned or not ref[5].any()


@pytest.mark.parametrize("n", [0, 1, 3, 12])
def test_escape_ranges_is_bit_identical(n):
    """The full alterations' least ranges (Rule 17(b)'s last moment, the judge's too): the same
    bits both ways, with a target keeping pace, one already at her closest, and a NaN."""
    from usv_guidance.kinematics import ESCAPE_ALTERATIONS_DEG

    alterations = np.asarray(ESCAPE_ALTERATIONS_DEG, dtype=float)
    rng = np.random.default_rng(970 + n)
    for case in range(15):
        head, v0 = float(rng.uniform(0, 360)), float(rng.choice([0.0, 1.5, 6.0]))
        te, tn = rng.uniform(-1500, 1500, n), rng.uniform(-1500, 1500, n)
        cog, sog, radius = rng.uniform(0, 360, n), rng.uniform(0, 8, n), rng.uniform(0, 40, n)
        if n >= 3 and case == 0:
            cog[0], sog[0] = head, v0          # keeping pace
            te[1], tn[1] = 0.0, 0.0            # on top of her: at her closest now
            sog[2] = np.nan
        args = ((0.0, 0.0, head, v0), alterations, (float(rng.choice([3.0, 10.0])), 0.5), 300.0,
                (te, tn, cog, sog, radius))
        ref, fast = both(kernels.escape_ranges, *args)
        assert agree(ref, fast) and ref.shape == (len(alterations), n)


@pytest.mark.parametrize("n", [0, 1, 7, 200])
@pytest.mark.parametrize("one_reach", [False, True])
def test_maybe_within_is_bit_identical(n, one_reach):
    """The squares' first cut of ``Traffic.within``: the same indices both ways, with NaN and
    inf positions, a square that overflows, a NaN and an infinite reach."""
    rng = np.random.default_rng(950 + n)
    for case in range(20):
        te, tn = rng.uniform(-5000, 5000, n), rng.uniform(-5000, 5000, n)
        reach = rng.uniform(0, 4000, 1 if one_reach else n)
        if n >= 7 and case == 0:
            te[0], tn[1], te[2], te[3] = np.nan, np.inf, 1e200, -1e200
            if not one_reach:
                reach[4], reach[5] = np.nan, np.inf
        ref, fast = both(kernels.maybe_within, te, tn, 30.0, -20.0, reach)
        assert agree(ref, fast) and ref.dtype == np.int64
        d = np.hypot(te - 30.0, tn + 20.0)
        with np.errstate(invalid="ignore"):
            assert set(np.flatnonzero(d < reach).tolist()) <= set(ref.tolist())   # none inside left out


@pytest.mark.parametrize("n", [0, 1, 7, 200])
def test_trigger_screen_is_bit_identical(n):
    """The book's first cut: the same targets both ways, and the reach's edge exactly: a target
    at the trigger range is out, one a hair inside is in; a NaN position or speed is out."""
    rng = np.random.default_rng(900 + n)
    m, horizon = 100.0, 600.0
    for case in range(20):
        te, tn = rng.uniform(-8000, 8000, n), rng.uniform(-8000, 8000, n)
        sog = rng.uniform(0, 12, n)
        v0 = float(rng.choice([0.0, 2.5, np.nan])) if case else 3.0
        if n >= 4 and case == 0:
            reach = m + max(v0, v0 + sog[0]) * horizon
            te[0], tn[0] = reach, 0.0                               # on the edge: out
            te[1], tn[1], sog[1] = np.nextafter(reach, 0.0), 0.0, sog[0]   # a hair inside: in
            te[2], sog[3] = np.nan, np.nan
        ref, fast = both(kernels.trigger_screen, te, tn, sog, 0.0, 0.0, v0, m, horizon)
        assert agree(ref, fast) and ref.shape == (n,)
        if n >= 4 and case == 0:
            assert ref[:4].tolist() == [False, True, False, False]
        if v0 != v0:
            assert not ref.any()
        loop = [bool(np.hypot(e, nn) < m + max(v0, v0 + s) * horizon) if s == s and v0 == v0 else False
                for e, nn, s in zip(te, tn, sog)]
        assert ref.tolist() == loop


@pytest.mark.parametrize("n", [0, 1, 2, 9])
def test_headings_cpa_is_bit_identical(n):
    rng = np.random.default_rng(800 + n)
    for case in range(20):
        headings = np.concatenate([rng.uniform(0, 360, 33), [0.0, 90.0, 180.0]])
        te, tn = rng.uniform(-2000, 2000, n), rng.uniform(-2000, 2000, n)
        cog, sog, radius = rng.uniform(0, 360, n), rng.uniform(0, 8, n), rng.uniform(0, 60, n)
        speed = float(rng.choice([0.0, 2.5, 6.0]))
        if n >= 2 and case == 0:
            sog[0], cog[1] = speed, np.nan           # one keeping pace (no relative motion at some heading), one NaN
        ref, fast = both(kernels.headings_cpa, headings, speed, 10.0, -20.0, te, tn, cog, sog, radius)
        assert agree(ref, fast) and ref.shape == headings.shape
        assert n or np.isinf(ref).all()


def test_warm_compiles_every_kernel():
    """A kernel first compiled inside a control step stalls it (seconds on a first run): the
    daemon calls warm() before its loop, so warm() must reach every one."""
    import numba

    warm()
    public = {name: f for name, f in vars(kernels._compiled()).items()
              if isinstance(f, numba.core.registry.CPUDispatcher)}
    assert len(public) >= 10
    assert [name for name, f in public.items() if not f.signatures] == []
    assert warm() == 0          # all there now: a daemon starting on a warm cache says no "compiled"


def test_warm_counts_the_kernels_it_compiled_not_those_it_loaded(monkeypatch):
    """Issue 30: every daemon start said "compiled the planner's kernels in 1.5 s (a first
    run...)", from a warm cache too (its test was the time taken). warm() now counts numba's
    compile events: one new kernel, one compile; the same again, none."""
    import numba

    from usv_guidance import warm as warm_module

    @numba.njit
    def fresh(x):
        return x + 1.0

    monkeypatch.setattr(warm_module, "_reach_every_kernel", lambda: fresh(1.0))
    assert warm_module.warm() == 1
    assert warm_module.warm() == 0


def chart(seed, w=40, h=30, fill=0.08):
    from usv_guidance.grid import OccupancyGrid

    rng = np.random.default_rng(seed)
    return OccupancyGrid.from_array(rng.uniform(0, 1, (w, h)) < fill)


@pytest.mark.parametrize("r", [0, 1, 3, 6])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_obstacle_distance_is_bit_identical(seed, r):
    grid = chart(seed, fill=0.02 * seed)
    rng = np.random.default_rng(seed + 10 * r)
    fx = np.concatenate([rng.uniform(-5, grid.width + 5, 400), [np.nan, np.inf, -np.inf, 1e300, 3.0, 3.5]])
    fy = np.concatenate([rng.uniform(-5, grid.height + 5, 400), [2.0, 2.0, 2.0, 2.0, np.nan, np.inf]])
    nx, ny = grid._nearest_obstacle_cells()
    ref, fast = both(kernels.obstacle_distance, fx, fy, nx, ny, grid._padded(r), r)
    assert agree(ref, fast)
    assert (ref[:400] > r + 2).any() and (r == 0 or (ref[:400] < r).any())   # the scan and the far field ran


@pytest.mark.parametrize("allow_off_grid", [False, True])
@pytest.mark.parametrize("seed", [4, 5, 6])
def test_segments_free_is_bit_identical(seed, allow_off_grid):
    grid = chart(seed)
    rng = np.random.default_rng(seed)
    for _ in range(30):
        x0, y0 = rng.uniform(-2, grid.width + 2), rng.uniform(-2, grid.height + 2)
        fx1 = np.concatenate([x0 + rng.normal(0, 6, 40), [x0 + 3.0, x0, x0 + 2.0, x0 + 80.0]])
        fy1 = np.concatenate([y0 + rng.normal(0, 6, 40), [y0 + 3.0, y0 + 1e-13, y0, 1.0]])
        ref, fast = both(kernels.segments_free, grid.occupied, x0, y0, fx1, fy1, allow_off_grid)
        assert agree(ref, fast), (x0, y0)
    # through a corner: both side cells count, on both paths
    occ = np.zeros((4, 4), bool)
    occ[2, 1] = True
    for flag in (True, False):
        with compiled_or_not(flag):
            assert not kernels.segments_free(occ, 1.5, 0.5, np.array([3.5]), np.array([2.5]), False)[0]
            assert kernels.segments_free(occ, 0.5, 0.5, np.array([0.5]), np.array([3.5]), False)[0]


@pytest.mark.parametrize("capped", [False, True])
@pytest.mark.parametrize("k", [1, 40, 240])
def test_turn_tracks_is_bit_identical(k, capped):
    rng = np.random.default_rng(k + capped)
    n = 50
    e0, n0 = rng.uniform(-500, 500, n), rng.uniform(-500, 500, n)
    head = rng.uniform(0, 360, n)
    delta = np.concatenate([rng.uniform(-180, 180, n - 4), [0.0, -0.0, 180.0, 1e-9]])
    v0 = rng.uniform(0, 6, n)
    dv = np.concatenate([rng.uniform(-6, 6, n - 3), [0.0, -0.0, 1e-12]])
    cap = np.where(rng.uniform(0, 1, n) < 0.3, np.inf, rng.uniform(0, 400, n))
    cap[:2] = 0.0
    dt = 0.75
    t_mid = dt * np.arange(1, k + 1) - 0.5 * dt
    ref, fast = both(kernels.turn_tracks, e0, n0, head, delta, v0, dv, cap, 12.5, 0.3, t_mid, dt, capped)
    for r, f in zip(ref, fast):
        assert agree(r, f)
    if capped and k > 1:   # some tracks stop at their cap, some never reach it
        assert (~ref[2]).any() and ref[2].all(axis=1).any()


@pytest.mark.parametrize("t_stop_s", [np.inf, 0.0, 37.5, 400.0])
def test_target_geometry_is_bit_identical(t_stop_s):
    rng = np.random.default_rng(int(min(t_stop_s, 1e3)))
    n = 300
    te, tn = rng.uniform(-2000, 2000, n), rng.uniform(-2000, 2000, n)
    cog = rng.uniform(0, 360, n)
    sog = np.concatenate([rng.uniform(0, 8, n - 3), [0.0, 0.0, 3.0]])
    radius = rng.uniform(0, 30, n)
    te[-3:], tn[-3:] = 12.0, -40.0          # at rest beside her, and one sitting on her: range 0
    te[-1], tn[-1] = 5.0, 7.0
    ref, fast = both(kernels.target_geometry, te, tn, cog, sog, radius, 5.0, 7.0, 1.2, -2.9, t_stop_s)
    for r, f in zip(ref, fast):
        assert agree(r, f)
    assert (ref[2] < 0).any() and (ref[2] > 0).any()     # approaches both passed and to come


def test_distinct_courses_is_identical():
    rng = np.random.default_rng(8)
    for _ in range(200):
        raw = np.concatenate([rng.uniform(-720, 720, 20), rng.choice([0.0, 0.25, 359.8, 360.0, -0.3, 180.0], 6)])
        raw = np.concatenate([raw, raw[:5] + rng.uniform(-0.6, 0.6, 5)])   # near-duplicates either side of 0.5
        ref, fast = both(kernels.distinct_courses, raw)
        assert agree(ref, fast)
        assert ((ref >= 0) & (ref < 360)).all() and len(ref) < len(raw)


@pytest.mark.parametrize("seed", [1, 2])
def test_first_off_water_is_identical(seed):
    grid = chart(seed, fill=0.03)
    rng = np.random.default_rng(seed)
    c, k = 30, 50
    east = np.cumsum(rng.normal(0.3, 0.4, (c, k)), axis=1) + rng.uniform(-1, grid.width, (c, 1))
    north = np.cumsum(rng.normal(0.3, 0.4, (c, k)), axis=1) + rng.uniform(-1, grid.height, (c, 1))
    east[0, 7] = np.nan
    for kk in (1, 20, 50, 51):
        ref, fast = both(kernels.first_off_water, grid.occupied, east, north, kk, (0.0, 0.0), 1.0)
        assert agree(ref, fast)
    assert (ref >= 0).any() and (ref == -1).any() and ref[0] <= 7


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_lsda_potential_is_bit_identical(seed):
    grid = chart(seed, fill=0.03)
    rng = np.random.default_rng(seed)
    fx = np.concatenate([rng.uniform(-2, grid.width + 2, 300), [5.0, 5.5]])
    fy = np.concatenate([rng.uniform(-2, grid.height + 2, 300), [5.0, 5.5]])
    nx, ny = grid._nearest_obstacle_cells()
    for rocks in (True, False):
        for xi, eta, rho0 in ((1.0, 4.5, 3.0), (0.3, 500.0, 6.5)):
            ref, fast = both(kernels.lsda_potential, fx, fy, 5.5, 5.5, nx, ny, grid._padded(4), 4, rocks, xi, eta, rho0)
            assert agree(ref, fast)
            assert ref[-1] == 0.0 or rocks   # the goal itself: no attraction, and no repulsion without rocks


def test_pick_descent_is_identical():
    rng = np.random.default_rng(3)
    for _ in range(500):
        n = 34
        free = rng.uniform(0, 1, n) < 0.8
        u_end = rng.choice([1.0, 2.0, 3.0, 5.0], n) + rng.normal(0, 0.05, n) * (rng.uniform() < 0.5)
        headings = np.concatenate([np.arange(32) * 11.25, rng.uniform(-400, 400, 2)])
        mask = rng.uniform(0, 1, n) < 0.7 if rng.uniform() < 0.5 else None
        args = (free, u_end, float(rng.uniform(1.5, 5.5)), headings, float(rng.uniform(-360, 720)), mask)
        ref, fast = both(kernels.pick_descent, *args)
        assert ref == fast



def test_a_passage_after_warm_compiles_nothing_more():
    """warm() compiles each kernel for the very types a passage gives it (the nearest-rock map's
    int32 indices, bool charts, float arrays): a new signature at sea would be compiled, or
    loaded from the cache, inside a control step."""
    import numba

    from conftest import SCENARIOS
    from usv_guidance.eval.imazu import imazu_scenarios
    from usv_guidance.eval.scales import SCALES
    from usv_guidance.scenario import load_scenario, parse_scenario
    from usv_guidance.sim.world import simulate

    from usv_guidance.planners import distance_field

    from usv_guidance.behaviours import arbiter, give_way, grounding, head_on, overtaking, steadiness, way_back, waypoint
    from usv_guidance.kernels import approach, cells, numeric, tracks

    warm()
    modules = (approach, cells, numeric, tracks, distance_field, arbiter, give_way, grounding, head_on, overtaking,
               steadiness, way_back, waypoint)
    dispatchers = [f for module in modules for f in vars(module).values()
                   if isinstance(f, numba.core.registry.CPUDispatcher)]
    before = {f: len(f.signatures) for f in dispatchers}
    simulate(load_scenario(SCENARIOS / "static_obstacles.toml"))      # rocks, traps
    simulate(load_scenario(SCENARIOS / "crossing.toml"))              # an encounter
    simulate(parse_scenario(imazu_scenarios(SCALES["model"])[20]))    # three ships at once
    assert {f.__name__: len(f.signatures) - n for f, n in before.items() if len(f.signatures) != n} == {}


def test_pairs_closest_approach_is_bit_identical():
    rng = np.random.default_rng(12)
    n = 40
    b = rng.uniform(-300, 300, (n, 2))
    a = b + rng.normal(0, 5, (n, 2))
    a[3] = b[3]                       # lying still
    a[4] = a[5] - b[5] + b[4]         # the same motion as vessel 5: no relative speed
    i, j = np.triu_indices(n, 1)
    for dt in (1.0, 0.25, 4.0):
        columns = [np.ascontiguousarray(x) for x in (b[:, 0], b[:, 1], a[:, 0], a[:, 1])]
        ref, fast = both(kernels.pairs_closest_approach, *columns, i, j, dt)
        for r, f in zip(ref, fast):
            assert agree(r, f)
        assert (ref[1] > 0).any() and (ref[1] < dt).any() and (ref[1] == dt).any()   # inside, at each end


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_candidate_ring_is_bit_identical(seed):
    """The ring of candidates, the rock-free radius round the own ship, which segments are free
    and Eq. (10) at every point: the same bits both ways, by rocks and in open water, near the
    chart's edge, with the goal inside the ring, and on a chart without rocks."""
    from usv_guidance.grid import OccupancyGrid

    grid = chart(seed, w=60, h=50, fill=0.01 * seed)
    empty = OccupancyGrid(60, 50)
    rng = np.random.default_rng(seed)
    base = np.arange(32) * 11.25
    sin, cos = np.sin(np.radians(base)), np.cos(np.radians(base))
    paths = {"segments": 0, "open": 0, "goal": 0}
    for g in (grid, empty):
        nx, ny = g._nearest_obstacle_cells()
        for _ in range(150):
            px, py = rng.uniform(-1, g.width + 1), rng.uniform(-1, g.height + 1)
            near = rng.uniform() < 0.3
            gx = px + rng.uniform(-1.4, 1.4) if near else rng.uniform(0, g.width)
            gy = py + rng.uniform(-1.4, 1.4) if near else rng.uniform(0, g.height)
            heading = float(rng.uniform(-30, 390))
            bearing = float(rng.uniform(0, 360))
            for potential in (True, False):
                args = ((px, py), (gx, gy), heading, bearing, (base, sin, cos), 1.5, (g.occupied, nx, ny, g._padded(4)),
                        4, potential, (1.0, 4.5, 3.0))
                ref, fast = both(kernels.candidate_ring, *args)
                for r, f in zip(ref, fast):
                    assert agree(r, f), (px, py, gx, gy)
            headings, fx, fy, free, clearance, u = ref
            assert len(u) == 0 and len(fx) == 34 and headings[32] == heading and headings[33] == bearing
            assert clearance == np.inf if g is empty else 0.0 <= clearance < np.inf
            paths["segments" if not free.all() else "open"] += 1
            paths["goal"] += fx[-1] == gx and fy[-1] == gy
    assert min(paths.values()) > 5, paths   # every branch ran


def test_candidate_ring_refuses_a_position_that_is_not_finite():
    grid = chart(1)
    nx, ny = grid._nearest_obstacle_cells()
    base = np.arange(8) * 45.0
    for flag in (True, False):
        with compiled_or_not(flag), pytest.raises(ValueError, match="not finite"):
            kernels.candidate_ring((np.nan, 3.0), (5.0, 5.0), 0.0, 0.0, (base, np.sin(np.radians(base)),
                                   np.cos(np.radians(base))), 1.5, (grid.occupied, nx, ny, grid._padded(4)), 4, True,
                                   (1.0, 4.5, 3.0))


def test_the_compiled_linspace_is_numpys():
    from usv_guidance.kernels.numeric import _linspace01

    for n in range(2, 3000):
        assert same(_linspace01(n), np.linspace(0.0, 1.0, n)), n


def test_on_rocks_is_identical():
    grid = chart(7, fill=0.1)
    rng = np.random.default_rng(7)
    east = np.concatenate([rng.uniform(-20, 60, 500), [np.nan, np.inf, -np.inf, 1e300, 0.0, 40.0, -1e-300]])
    north = np.concatenate([rng.uniform(-20, 50, 500), [1.0, 1.0, 1.0, 1.0, 30.0, 0.0, 2.0]])
    for origin, cell in (((0.0, 0.0), 1.0), ((-3.5, 2.25), 0.75)):
        ref, fast = both(kernels.on_rocks, grid.occupied, east, north, origin, cell)
        assert agree(ref, fast)
        assert ref.any() and not ref.all() and not ref[500:].any()   # rocks, water, and nothing off the chart
    # the grid's own query is the kernel's, scalars and arrays alike
    ix, iy = np.argwhere(grid.occupied)[0]
    assert grid.is_occupied(ix + 0.5, iy + 0.5) and grid.is_occupied(np.array([[ix + 0.5]]), iy + 0.5).shape == (1, 1)
