"""The planner's inner loops, each as a NumPy reference and a compiled twin (numba).

The decision layer scores every candidate manoeuvre against every target over a predicted
horizon: arrays of candidates x targets x samples (54 x 20 x 240 in a busy meeting). In
NumPy each is a handful of whole-array passes, each allocating an array that size; the
compiled twin makes one pass with no temporaries.

The two give **bit-identical** results, so a decision never depends on which one ran:
each twin does the same float64 operations in the same order (``math.hypot``, ``sin`` and
``cos`` are the C library's, as NumPy's are here; a mean is NumPy's pairwise summation,
reproduced in ``_pairwise_sum``; an argmin keeps the first least value and the first NaN;
``np.minimum`` of two equal values gives the second, which tells -0.0 from 0.0; ``np.mod``
is fmod moved to the divisor's sign). An angle from ``atan2`` is the C library's on both
paths (``geometry.atan2_deg``): NumPy's ``arctan2`` is another routine on CPUs with AVX-512, so a
decision taken with it would depend on the machine. Where a square of a
range rules a sample out (``SURELY`` in the twins), hypot is skipped only where it provably
could not change the answer. ``tests/test_kernels.py`` checks every pair on random inputs,
and ``tests/test_compiled_identity.py`` checks that whole passages choose the same moves
both ways. The kernels are geometry: which COLREGS rule applies to a meeting, and so
which test it must pass, is decided in plain Python (the way back's kernel is handed
each meeting's flags).

The compiled path is the default. ``use_reference()`` (a context manager) or the
environment variable ``USV_GUIDANCE_KERNELS=reference`` (read once, at import) select the
NumPy one. numba itself is imported at the first call, not with the package (it costs
a few tenths of a second; ``usv-guidance --help`` must not pay them), and each kernel is
compiled once and cached on disk; ``warm()`` does both ahead of a control loop.
"""

from __future__ import annotations

import math
import os
from contextlib import contextmanager

import numpy as np

# A square of a range, de * de + dn * dn, is within 3 ulp of the true square, and hypot (the C
# library's or Python's) within 1 ulp of the true range: a square above SURELY x another proves
# the range hypot gives is larger too, so a square can rule a range out before hypot runs.
SURELY = 1.0 + 1e-6

_reference = os.environ.get("USV_GUIDANCE_KERNELS", "").strip().lower() == "reference"
_jit = None   # the compiled module, once imported


def compiled() -> bool:
    """True when the compiled kernels are in use."""
    return not _reference


@contextmanager
def use_reference(flag: bool = True):
    """Run the NumPy references (``flag`` True) or the compiled twins inside the block."""
    global _reference
    before = _reference
    _reference = bool(flag)
    try:
        yield
    finally:
        _reference = before


def _f(x):
    """A C-ordered, writeable float64 array (numba compiles one version per layout and flag: a
    read-only broadcast or a strided slice would be a new compilation at sea). Most already
    are: those are passed on after three attribute reads (np.require takes ~3 us a call)."""
    if type(x) is np.ndarray and x.dtype.char == "d" and x.flags.carray:
        return x
    return np.require(x, dtype=np.float64, requirements="CW")


def _b(x):
    if type(x) is np.ndarray and x.dtype.char == "?" and x.flags.carray:
        return x
    return np.require(x, dtype=np.bool_, requirements="CW")


def _i(x):
    """An index array in its own integer type (the nearest-rock map's int32), C-ordered and writeable."""
    if type(x) is np.ndarray and x.flags.carray:
        return x
    return np.require(x, requirements="CW")


def _compiled():
    global _jit
    if _jit is None:
        from usv_guidance import kernels_jit

        _jit = kernels_jit
    return _jit


def warm() -> None:
    """Import numba and compile (or load from the cache) every kernel now, on tiny inputs, with
    the escape's distance field (``planners.distance_field``): a first use inside a control
    step would stall it (seconds on a machine's first run, tenths of a second from the cache).
    ``tests/test_kernels.py`` checks that every kernel is reached."""
    from usv_guidance.planners.distance_field import warm as warm_distance_field

    warm_distance_field()
    if _reference:
        return
    from usv_guidance.grid import OccupancyGrid

    z = np.zeros((2, 3))
    one = np.ones(2)
    yes = np.ones(2, dtype=bool)
    chart = OccupancyGrid(4, 4).mark_cells([(2, 2)])   # the nearest-rock map's own index type (int32 here)
    occ = chart.occupied
    idx, _ = chart._nearest_obstacle_cells()
    pad = chart._padded(1)
    closest_approach(z, z, z, z, np.zeros(2), 50.0)
    closest_approach(z, z, z, z, np.zeros(2), 0.0)
    for safe_m in (50.0, 0.0):
        target_approach(z, z, np.ones(3), one, one, one, one, one, 0.0, 0.0, safe_m)
    rows = np.arange(2)
    way_back_waits(rows, rows, one, one, z, z, np.ones((2, 2)), 5.0, 5.0, one, one, one, one, np.zeros(2),
                   ~yes, yes, yes, one, np.array([0.0, 1.0]), 10.0, 1.0, 1.0, 1.0, 1.0, 3, 5.0, 1.2, 1.1)
    for capped in (False, True):
        turn_tracks(one, one, one, one, one, one, one, 1.0, 1.0, np.ones(3), 1.0, capped)
    candidate_tracks(0.0, 0.0, 0.0, 1.0, one, one, one, 1.0, 1.0, 10.0, 3)
    escape_ranges(0.0, 0.0, 0.0, 1.0, one, 1.0, 1.0, 10.0, 3, one, one, one, one, one)
    target_geometry(one, one, one, one, one, 0.0, 0.0, 1.0, 1.0, np.inf)
    for intrusion in (None, z):
        collision_cost(z, z, np.zeros(3), z, intrusion, 10.0, 1.0, 1.25, 1.1, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
    three, pair = np.ones(3), np.zeros((2, 2), dtype=np.int64)   # 3 candidates, 2 targets, 2 encounters
    for intrusion in (None, z.T):
        arbiter_terms(three, three, three, z.T, z.T, one, intrusion, three, z.T, z.T, z.T, z.T, one, one, one, one,
                      one, ~yes, pair, np.ones((2, 2)), np.ones((3, 2), dtype=np.int64), one,
                      np.zeros((3, 1), dtype=np.int64), np.array([0.0, 1.0]),
                      np.append(np.ones(18), 1.0 if intrusion is None else 0.0), np.ones(21))
    target_geometry(one, one, one, one, one, 0.0, 0.0, 1.0, 1.0, 10.0)
    trigger_screen(one, one, one, 0.0, 0.0, 1.0, 5.0, 60.0)
    maybe_within(one, one, 0.0, 0.0, one)
    for planned in (False, True):
        encounter_screen(one, one, one, one, one, 0.0, 0.0, 1.0, 1.0, np.inf, 1.0, planned, 1.0, 1.0, 10.0, 1.0, 5.0,
                         60.0)
    distinct_courses(np.array([1.0, 361.2, 90.0]))
    headings_cpa(one, 1.0, 0.0, 0.0, one, one, one, one, one)
    lsda_potential(one, one, 0.0, 0.0, idx, idx, pad, 1, True, 1.0, 1.0, 3.0)
    none, _ = OccupancyGrid(2, 2)._nearest_obstacle_cells()   # a chart without rocks
    lsda_potential(one, one, 0.0, 0.0, none, none, pad, 1, False, 1.0, 1.0, 3.0)
    pick_descent(yes, one, 2.0, one, 0.0)
    pick_descent(yes, one, 2.0, one, 0.0, yes)
    first_off_water(occ, np.ones((2, 3)), np.ones((2, 3)), 2, (0.0, 0.0), 1.0)
    on_rocks(occ, one, one, (0.0, 0.0), 1.0)
    obstacle_distance(one, one, idx, idx, pad, 1)
    candidate_ring(0.5, 0.5, 3.0, 3.0, 0.0, 45.0, one, one, one, 1.5, occ, idx, idx, pad, 1, True, 1.0, 1.0, 3.0)
    segments_free(occ, 0.5, 0.5, one, one, False)
    pairs_closest_approach(np.zeros(2), np.zeros(2), np.ones(2), np.ones(2), np.zeros(1, dtype=int),
                           np.ones(1, dtype=int), 1.0)


def closest_approach(east, north, pe, pn, radius, safe_distance_m: float):
    """Closest approach of C own-ship tracks ``east``/``north`` [C, K] to N straight tracks
    ``pe``/``pn`` [N, K] sampled at the same K times. Returns ``kmin`` [C, N] (the sample of
    the least range, the first if several), ``dmin`` [C, N] (that range, centre to centre),
    ``de``/``dn`` [C, N] (own minus target there) and, when ``safe_distance_m`` > 0,
    ``intrusion`` [C, N]: the mean over the K samples of max(0, 1 - (range - radius) / m)
    (else None)."""
    if not _reference:
        k = _compiled()
        if safe_distance_m:
            return k.closest_approach(_f(east), _f(north), _f(pe), _f(pn), _f(radius), float(safe_distance_m))
        kmin, dmin, de, dn, _ = k.closest_approach(_f(east), _f(north), _f(pe), _f(pn), _f(radius), 0.0)
        return kmin, dmin, de, dn, None
    de = east[:, None, :] - pe[None, :, :]                              # [C, N, K]
    dn = north[:, None, :] - pn[None, :, :]
    dist = np.hypot(de, dn)
    kmin = np.argmin(dist, axis=2)                                      # [C, N]
    idx = kmin[..., None]
    dmin = np.take_along_axis(dist, idx, axis=2)[..., 0]
    de_at = np.take_along_axis(de, idx, axis=2)[..., 0]
    dn_at = np.take_along_axis(dn, idx, axis=2)[..., 0]
    intrusion = None
    if safe_distance_m:
        intrusion = np.clip(1.0 - (dist - radius[None, :, None]) / safe_distance_m, 0.0, None).mean(axis=2)
    return kmin, dmin, de_at, dn_at, intrusion


def target_approach(east, north, t, te, tn, cog_deg, sog, radius, own_e: float, own_n: float, safe_distance_m: float):
    """Every candidate's closest approach to every target sailing straight on: C own-ship tracks
    ``east``/``north`` [C, K] at times ``t`` [K], from (``own_e``, ``own_n``) now, and N targets
    at (``te``, ``tn``) [N] on ``cog_deg`` at ``sog`` [N] with hull ``radius`` [N]. Returns
    ``cpa`` [C, N] (to the hull's edge), ``tcpa`` [C, N], the own ship's position relative to
    each there (``rel_e``, ``rel_n``) [C, N], the intrusion [C, N] (``closest_approach``; None
    when ``safe_distance_m`` is 0) and the present range [N] (to the hull's edge). The present
    range counts too: a target already at her closest has tcpa 0."""
    if not _reference:
        cpa, tcpa, rel_e, rel_n, intrusion, now = _compiled().target_approach(
            _f(east), _f(north), _f(t), _f(te), _f(tn), _f(cog_deg), _f(sog), _f(radius), float(own_e), float(own_n),
            float(safe_distance_m))
        return cpa, tcpa, rel_e, rel_n, intrusion if safe_distance_m else None, now
    from usv_guidance.kinematics import straight_positions

    pe, pn = straight_positions(te, tn, cog_deg, sog, t)                       # [N, K]
    kmin, dmin, de_at, dn_at, intrusion = closest_approach(east, north, pe, pn, radius, safe_distance_m)
    now = np.hypot(own_e - te, own_n - tn)                                     # [N]
    at_now = now[None, :] <= dmin
    cpa = np.where(at_now, now[None, :], dmin) - radius[None, :]
    tcpa = np.where(at_now, 0.0, t[kmin])
    rel_e = np.where(at_now, (own_e - te)[None, :], de_at)
    rel_n = np.where(at_now, (own_n - tn)[None, :], dn_at)
    return cpa, tcpa, rel_e, rel_n, intrusion, now - radius


def escape_ranges(e0: float, n0: float, head_deg: float, v0: float, alterations_deg, turn_rate_deg_s: float,
                  accel_mps2: float, horizon_s: float, samples: int, te, tn, cog_deg, sog, radius):
    """[A, N] ``kinematics.escape_ranges_m`` in one call: the least range (to each hull's edge, now
    included) to N straight-sailing targets of each of A full alterations ``alterations_deg`` [A]
    off ``head_deg``, flown from (``e0``, ``n0``) at ``v0`` (``candidate_tracks``, no cap, then
    ``target_approach``)."""
    if not _reference:
        return _compiled().escape_ranges(float(e0), float(n0), float(head_deg), float(v0), _f(alterations_deg),
                                         float(turn_rate_deg_s), float(accel_mps2), float(horizon_s), int(samples),
                                         _f(te), _f(tn), _f(cog_deg), _f(sog), _f(radius))
    heads = head_deg + alterations_deg
    c = len(heads)
    t, east, north = candidate_tracks(e0, n0, head_deg, v0, heads, np.full(c, float(v0)), np.full(c, np.inf),
                                      turn_rate_deg_s, accel_mps2, horizon_s, samples)
    return target_approach(east, north, t, te, tn, cog_deg, sog, radius, e0, n0, 0.0)[0]


def _sample_times(horizon_s: float, samples: int):
    """The step ``dt`` and the times [K] at the end and the middle of each of ``samples`` steps over
    ``horizon_s``: the clock every predicted track (the candidates', the way back's) is sampled on."""
    dt = horizon_s / samples
    t = dt * np.arange(1, samples + 1)
    return dt, t, t - 0.5 * dt


def way_back_waits(rows, index, head_deg, speed_mps, pred_east, pred_north, tcpa_s, gx: float, gy: float, te, tn,
                   cog_deg, sog, radius, lying, beam, no_port, ref_deg, waits, h: float, m: float, cruise: float,
                   turn_rate_deg_s: float, accel_mps2: float, k: int, port_tol_deg: float, range_clear_m: float,
                   cpa_clear_m: float):
    """[R] the way back's wait (``behaviours.way_back.wait_horizons``) for the candidates ``rows``
    [R] (indices into ``head_deg``/``speed_mps`` [C] and their predicted tracks ``pred_east``/
    ``pred_north`` [C, K']) against the M vessels met, ``index`` [M] (indices into the traffic's
    ``te``, ``tn``, ``cog_deg``, ``sog``, ``radius``, ``lying`` [N]), each sailing straight on:
    the first of ``waits`` (in horizons ``h``) after which, held on from the predicted end,
    turning for the goal (``gx``, ``gy``) at ``turn_rate_deg_s``, speeding up to ``cruise`` at
    ``accel_mps2`` (``k`` samples over one horizon, stopping at the goal) keeps every one beyond
    ``cpa_clear_m``; and where that turn is more than ``port_tol_deg`` to port of a meeting's
    ``ref_deg`` [M] and the meeting forbids it (``no_port`` [M], not for a vessel ``lying``
    stopped), that meeting has ended: passed (its closest approach, ``tcpa_s`` [C, N], came
    within the horizon, or is behind at the wait's end), the range beyond ``range_clear_m``,
    and where ``beam`` [M], the other abaft the beam. ``waits[-1]`` where none does; 0 for a
    candidate that ends within 0.01 ``m`` of the goal."""
    if not _reference:
        return _compiled().way_back_waits(
            _i(rows), _i(index), _f(head_deg), _f(speed_mps), _f(pred_east), _f(pred_north), _f(tcpa_s), float(gx),
            float(gy), _f(te), _f(tn), _f(cog_deg), _f(sog), _f(radius), _b(lying), _b(beam), _b(no_port),
            _f(ref_deg), _f(waits), float(h), float(m), float(cruise), float(turn_rate_deg_s), float(accel_mps2),
            int(k), float(port_tol_deg), float(range_clear_m), float(cpa_clear_m))
    from usv_guidance.geometry import atan2_deg, turn_deg, wrap_deg_180

    out = np.zeros(len(rows))
    dt, t, t_mid = _sample_times(h, k)
    todo = np.flatnonzero(np.hypot(gx - pred_east[rows, -1], gy - pred_north[rows, -1]) > 0.01 * m)
    if not len(todo):      # every one ends at the goal: nothing is left to do
        return out
    c = rows[todo]
    cog = np.radians(cog_deg[index])
    vx, vy = sog[index] * np.sin(cog), sog[index] * np.cos(cog)
    tx, ty, rad = te[index], tn[index], radius[index]
    beam = beam & ~lying[index]
    no_port = no_port & ~lying[index]
    # axes: R candidates, W waits, M vessels met, K samples of the turn back
    hd = head_deg[c][:, None]                                                   # [R, 1]
    rad0 = np.radians(hd)
    sp = speed_mps[c][:, None]
    ve0, vn0 = sp * np.sin(rad0), sp * np.cos(rad0)
    # where each candidate is after the horizon and each wait, held on its course and speed
    ex = pred_east[c, -1][:, None] + ve0 * waits[None, :] * h                  # [R, W]
    ey = pred_north[c, -1][:, None] + vn0 * waits[None, :] * h
    to_goal = atan2_deg(gx - ex, gy - ey)
    delta = np.broadcast_to(turn_deg(hd, to_goal), ex.shape)                  # [R, W]
    dist = np.hypot(gx - ex, gy - ey)                                           # she stops at the waypoint
    east, north, under_way = turn_tracks(
        ex.ravel(), ey.ravel(), np.broadcast_to(hd, ex.shape).ravel(), np.ascontiguousarray(delta).ravel(),
        np.broadcast_to(sp, ex.shape).ravel(), np.broadcast_to(cruise - sp, ex.shape).ravel(), dist.ravel(),
        turn_rate_deg_s, accel_mps2, t_mid, dt, True)
    east, north, under_way = (a.reshape(ex.shape + (k,)) for a in (east, north, under_way))   # [R, W, K]
    # every vessel met, where the horizon and the wait leave her: [W, M]
    later = h * (1.0 + waits)[:, None]
    qx, qy = tx[None, :] + vx[None, :] * later, ty[None, :] + vy[None, :] * later
    rx, ry = qx[None] - ex[..., None], qy[None] - ey[..., None]                 # [R, W, M] target minus own
    ended = np.ones(rx.shape, dtype=bool)
    port = (wrap_deg_180(to_goal[..., None] - ref_deg) < -port_tol_deg) & no_port   # [R, W, M]
    if port.any():
        wx, wy = vx - ve0[..., None], vy - vn0[..., None]                       # [R, 1, M]
        tcpa_end = -(rx * wx + ry * wy) / np.maximum(wx * wx + wy * wy, 1e-12)
        ended = (tcpa_s[np.ix_(c, index)] < h - 1e-9)[:, None, :] | (tcpa_end <= 0.0)
        ended &= np.hypot(rx, ry) - rad > range_clear_m
        if beam.any():
            rel = (atan2_deg(rx, ry) - hd[..., None]) % 360.0
            ended &= ~beam | ((rel > 90.0) & (rel < 270.0))
    ok = ended | ~port
    # the least range of each turn back to each vessel met (to her hull), over the samples
    # before she is at the waypoint: what passes over it after that is not her way
    px = qx[..., None] + vx[None, :, None] * t                                  # [W, M, K]
    py = qy[..., None] + vy[None, :, None] * t
    apart = np.hypot(east[:, :, None, :] - px[None], north[:, :, None, :] - py[None])
    gap = np.where(under_way[:, :, None, :], apart, np.inf).min(axis=-1) - rad  # [R, W, M]
    clear = (ok & (gap >= cpa_clear_m)).all(axis=-1)                            # [R, W]
    out[todo] = np.where(clear.any(axis=1), waits[np.argmax(clear, axis=1)], waits[-1])
    return out


def arbiter_terms(head_deg, factor, speed_mps, cpa, tcpa, range_m, intrusion, t_ground_s, pred_east, pred_north,
                  rel_east, rel_north, cog_deg, te, tn, sog, radius, lying, enc_i, enc_f, rule_i, rule_weight, meet_i,
                  waits, scalars, weights):
    """Every behaviour's term for C candidates in one compiled pass, the way back included
    (``behaviours.arbiter.terms_of``; compiled only: the reference is the behaviour modules
    themselves, ``terms_of`` under ``use_reference``; ``tests/test_arbiter_compiled.py``
    compares the two bit for bit).

    The candidates' courses, speed factors and speeds [C]; the prediction's ``cpa``/``tcpa``/
    ``rel_east``/``rel_north`` [C, N], ``range_m`` [N], ``intrusion`` [C, N] or None,
    ``t_ground_s`` [C] and tracks ``pred_east``/``pred_north`` [C, K]; the targets' ``cog_deg``,
    ``te``/``tn``, ``sog``, ``radius`` and ``lying`` (stopped) [N]; each encounter's target
    index and risk weight (``enc_i`` [2, E]; weight 0 plain, 1 bound to keep: none on the
    candidates that keep, 2 Rule 17(b)) and course and speed at its start (``enc_f`` [2, E]);
    each rule row's encounter, form and latch (``rule_i`` [3, R]; forms: 1 crossing give-way,
    2 head-on, 3 overtaking abaft the other's beam, 4 forward of it, 5 stand-on bound to keep,
    6 stand-on with nothing to keep, 7 stand-on, no port turn) and the weight of a port turn
    (``rule_weight`` [R]); the way back's meetings: encounter, abaft-the-beam test, no port turn
    (``meet_i`` [3, M]; none: no way back) and ``waits`` (in horizons); ``scalars``: horizon,
    m, the nominal course, whether there is a previous decision, its course and speed factor,
    whether the waypoint term measures the distance left at the end, the goal east and north,
    the distance to it now, cruise speed, turn rate, acceleration, the turn back's samples, the
    range and closest approach that clear a meeting, how many of the cheapest candidates have
    their way back worked out first, how many runners-up, and 1.0 when ``intrusion`` is None
    (else 0.0); ``weights`` as ``behaviours.arbiter._WEIGHTS`` lists them. Returns the terms [5 + R, C] (collision risk,
    grounding, rule 8, waypoint, each rule, the way back), which rules are present [R] (a
    latched rule with no candidate still closing is not), the total [C] (the sum of those
    present in that order, then the way back), and ``arbiter._picks``: [best, reference, the
    target nearest to the best or -1, how many runners-up, the runners-up...]."""
    return _compiled().arbiter_terms(
        _f(head_deg), _f(factor), _f(speed_mps), _f(cpa), _f(tcpa), _f(range_m),
        _f(cpa if intrusion is None else intrusion), _f(t_ground_s), _f(pred_east), _f(pred_north), _f(rel_east),
        _f(rel_north), _f(cog_deg), _f(te), _f(tn), _f(sog), _f(radius), _b(lying), _i(enc_i), _f(enc_f), _i(rule_i), _f(rule_weight), _i(meet_i), _f(waits),
        _f(scalars), _f(weights))


def collision_cost(cpa, tcpa, range_m, w, intrusion, horizon_s: float, m: float, margin: float,
                   clear_factor: float, w_risk: float, w_near: float, w_under: float, w_collision: float,
                   w_depth: float, w_intrusion: float):
    """[C] the safety behaviour's collision-risk cost (``behaviours.safety.collision_risk``, whose
    docstring gives the terms) of C candidates against N targets: closest approaches ``cpa``
    [C, N] at ``tcpa`` [C, N], present ranges ``range_m`` [N], weights ``w`` [C, N] and the
    ``intrusion`` [C, N] (or None: none), for a safe distance ``m``."""
    if not _reference:
        none = intrusion is None
        return _compiled().collision_cost(_f(cpa), _f(tcpa), _f(range_m), _f(w), _f(cpa if none else intrusion), none,
                                          float(horizon_s), float(m), float(margin), float(clear_factor),
                                          float(w_risk), float(w_near), float(w_under), float(w_collision),
                                          float(w_depth), float(w_intrusion))
    urgency = 1.0 / (1.0 + np.maximum(tcpa, 0.0) / horizon_s)
    # inside m already, the breach is now, whatever comes later: no discount for a candidate
    # whose approach goes on closing to the horizon's end
    urgency = np.where(range_m[None, :] < m, 1.0, urgency)
    shortfall = np.clip(1.0 - cpa / (margin * m), 0.0, None)
    depth = np.clip(1.0 - cpa / m, 0.0, None)
    inside = intrusion if intrusion is not None else 0.0
    near = np.clip((clear_factor * m - cpa) / ((clear_factor - 1.0) * m), 0.0, 1.0)
    cost = w * (urgency * (w_risk * shortfall ** 2 + w_near * near + w_under * (cpa < m) + w_collision * (cpa < m / 3.0))
                + w_depth * depth + w_intrusion * inside)
    return cost.sum(axis=1)


def turn_tracks(e0, n0, head_deg, delta_deg, v0, dv, cap, turn_rate_deg_s: float, accel_mps2: float, t_mid, dt: float,
                capped: bool):
    """Tracks of N vessels [N] from (``e0``, ``n0``) on ``head_deg``, each turning by ``delta_deg``
    at ``turn_rate_deg_s`` and changing speed from ``v0`` by ``dv`` at ``accel_mps2``, sampled
    at the mid-step times ``t_mid`` [K] (steps of ``dt``); with ``capped``, each stops once it
    has travelled ``cap``. Returns east, north [N, K] (the end of each step) and ``under_way``
    [N, K] (not yet at the cap when the step began). ``kinematics.predict_tracks`` and the
    way back (``behaviours.way_back``) both fly their manoeuvres with it."""
    if not _reference:
        return _compiled().turn_tracks(_f(e0), _f(n0), _f(head_deg), _f(delta_deg), _f(v0), _f(dv), _f(cap),
                                       float(turn_rate_deg_s), float(accel_mps2), _f(t_mid), float(dt), bool(capped))
    delta = delta_deg[:, None]
    turned = np.sign(delta) * np.minimum(turn_rate_deg_s * t_mid[None, :], np.abs(delta))
    heading = np.radians(head_deg[:, None] + turned)
    speed = v0[:, None] + np.sign(dv[:, None]) * np.minimum(accel_mps2 * t_mid[None, :], np.abs(dv[:, None]))
    step = speed * dt
    travel = np.cumsum(step, axis=1)
    under_way = (travel - step) < cap[:, None]
    if capped:
        step = np.clip(cap[:, None] - (travel - step), 0.0, step)
    east = e0[:, None] + np.cumsum(step * np.sin(heading), axis=1)
    north = n0[:, None] + np.cumsum(step * np.cos(heading), axis=1)
    return east, north, under_way


def candidate_tracks(e0: float, n0: float, head_deg: float, v0: float, headings_deg, speeds_mps, cap,
                     turn_rate_deg_s: float, accel_mps2: float, horizon_s: float, samples: int):
    """``kinematics.predict_tracks``: C courses and speeds ``headings_deg``/``speeds_mps`` [C]
    flown from one state (``e0``, ``n0``, ``head_deg``, ``v0``), each turned the short way
    (``geometry.turn_deg``) at ``turn_rate_deg_s`` and reached at ``accel_mps2``, travelling at
    most ``cap`` [C] (inf: no cap), at ``samples`` times over ``horizon_s`` (``turn_tracks``).
    Returns t [K], east [C, K], north [C, K]."""
    if not _reference:
        return _compiled().candidate_tracks(float(e0), float(n0), float(head_deg), float(v0), _f(headings_deg),
                                            _f(speeds_mps), _f(cap), float(turn_rate_deg_s), float(accel_mps2),
                                            float(horizon_s), int(samples))
    from usv_guidance.geometry import turn_deg

    dt, t, t_mid = _sample_times(horizon_s, samples)
    c = len(headings_deg)
    delta = np.asarray(turn_deg(head_deg, headings_deg), dtype=float).reshape(c)
    east, north, _ = turn_tracks(np.full(c, float(e0)), np.full(c, float(n0)), np.full(c, float(head_deg)), delta,
                                 np.full(c, float(v0)), speeds_mps - v0, cap, turn_rate_deg_s, accel_mps2, t_mid,
                                 dt, bool(np.isfinite(cap).any()))
    return t, east, north


def target_geometry(te, tn, cog_deg, sog, radius, e0: float, n0: float, ove: float, ovn: float, t_stop_s: float):
    """Range, closest approach (both to the edge of each hull, ``radius``), its signed time and
    the closing speed of N targets (arrays [N]: position, course, speed) from an own ship at
    (``e0``, ``n0``) sailing (``ove``, ``ovn``) until ``t_stop_s`` and lying stopped after it
    (at her waypoint; ``inf``: she sails on)."""
    if not _reference:
        return _compiled().target_geometry(_f(te), _f(tn), _f(cog_deg), _f(sog), _f(radius), float(e0), float(n0), float(ove),
                                           float(ovn), float(t_stop_s))
    from usv_guidance.colregs import cpa_tcpa

    cog = np.radians(cog_deg)
    rx, ry = te - e0, tn - n0
    tvx, tvy = sog * np.sin(cog), sog * np.cos(cog)
    vx, vy = tvx - ove, tvy - ovn
    rng = np.hypot(rx, ry)
    cpa, tcpa = cpa_tcpa(rx, ry, vx, vy, t_stop_s)
    cpa, tcpa = np.atleast_1d(cpa), np.atleast_1d(tcpa)
    if np.isfinite(t_stop_s):   # after the stop the own ship is a fixed point: the target's own motion decides
        cpa2, t2 = cpa_tcpa(rx + vx * t_stop_s, ry + vy * t_stop_s, tvx, tvy)
        cpa2, t2 = np.atleast_1d(cpa2), np.atleast_1d(t2)
        second = (cpa2 < cpa) & (t2 > 0)
        cpa, tcpa = np.where(second, cpa2, cpa), np.where(second, t_stop_s + t2, np.minimum(tcpa, t_stop_s))
    with np.errstate(invalid="ignore", divide="ignore"):
        closing = np.where(rng > 0, -(rx * vx + ry * vy) / np.where(rng > 0, rng, 1.0), 0.0)
    return rng - radius, cpa - radius, tcpa, closing


def maybe_within(te, tn, e0: float, n0: float, reach):
    """The indices of the points (``te``, ``tn``) [N] whose square of the range from (``e0``,
    ``n0``) is not above ``reach``'s square x ``SURELY`` (``reach`` [N], or [1] for all): every
    point whose range (hypot) is under the reach is among them (``traffic.Traffic.within``
    decides those few by hypot). A square past 1e308 is inf; a NaN is out."""
    if not _reference:
        return _compiled().maybe_within(_f(te), _f(tn), float(e0), float(n0), _f(reach))
    de, dn = te - e0, tn - n0
    with np.errstate(over="ignore", invalid="ignore"):
        return np.flatnonzero(de * de + dn * dn <= reach * reach * SURELY)


def trigger_screen(te, tn, sog, e0: float, n0: float, v0: float, m: float, horizon_s: float):
    """[N] True for the targets at (``te``, ``tn``) [N] making ``sog`` [N] that lie inside Eq. (14)'s
    trigger range from (``e0``, ``n0``) even on a collision course: the range (hypot) under
    ``m + max(v0, v0 + sog) * horizon_s`` (``encounters.trigger_range_m``; a NaN of either
    speed is no reach) -- the encounter book's first cut of every target, every step."""
    if not _reference:
        return _compiled().trigger_screen(_f(te), _f(tn), _f(sog), float(e0), float(n0), float(v0), float(m),
                                          float(horizon_s))
    return np.hypot(te - e0, tn - n0) < m + np.maximum(v0, v0 + sog) * horizon_s


def encounter_screen(te, tn, cog_deg, sog, radius, e0: float, n0: float, ove: float, ovn: float, t_stop_s: float,
                     v_own: float, planned: bool, pve: float, pvn: float, p_t_stop_s: float, v_planned: float,
                     m: float, horizon_s: float):
    """The encounter book's look at N targets (``encounters.EncounterBook.update``): their range,
    closest approach, its time and closing speed from the own ship (``target_geometry``; at
    (``e0``, ``n0``) with velocity (``ove``, ``ovn``), speed ``v_own``, stopping at ``t_stop_s``),
    and which of them Eq. (14) puts in reach of an encounter (closest approach under ``m``,
    ahead, and within the trigger range ``m + max(v, closing) * horizon_s``). With ``planned``,
    the same from the course she is about to take (velocity (``pve``, ``pvn``), speed
    ``v_planned``, stopping at ``p_t_stop_s``): a target in reach there only is in reach too,
    with that course's closest approach, time and closing speed. Returns range, cpa, tcpa,
    closing [N], ``look`` [N] and ``use`` [N] (in reach on the planned course only)."""
    if not _reference:
        return _compiled().encounter_screen(_f(te), _f(tn), _f(cog_deg), _f(sog), _f(radius), float(e0), float(n0),
                                            float(ove), float(ovn), float(t_stop_s), float(v_own), bool(planned),
                                            float(pve), float(pvn), float(p_t_stop_s), float(v_planned), float(m),
                                            float(horizon_s))
    rng, cpa, tcpa, closing = target_geometry(te, tn, cog_deg, sog, radius, e0, n0, ove, ovn, t_stop_s)
    # Eq. (14)'s trigger range, m + v*t with v the larger of the own and the closing speed
    look = (cpa < m) & (tcpa > 0) & (rng < m + np.maximum(v_own, closing) * horizon_s)
    use = np.zeros(len(te), dtype=bool)
    if planned:  # a risk on the course she is about to take is a risk too
        p_rng, p_cpa, p_tcpa, p_closing = target_geometry(te, tn, cog_deg, sog, radius, e0, n0, pve, pvn, p_t_stop_s)
        ahead = (p_cpa < m) & (p_tcpa > 0) & (p_rng < m + np.maximum(v_planned, p_closing) * horizon_s)
        use = ahead & ~look
        cpa, tcpa, closing = np.where(use, p_cpa, cpa), np.where(use, p_tcpa, tcpa), np.where(use, p_closing, closing)
        look |= ahead
    return rng, cpa, tcpa, closing, look, use


def headings_cpa(headings_deg, speed_mps: float, own_e: float, own_n: float, te, tn, cog_deg, sog, radius):
    """[H] the closest approach (``colregs.cpa_tcpa``, to the edge of each hull ``radius``) to the
    nearest of N targets (arrays [N]: position, course, speed) if the own ship, at (``own_e``,
    ``own_n``), sails each of the H ``headings_deg`` at ``speed_mps``; inf with no target."""
    if not _reference:
        return _compiled().headings_cpa(_f(headings_deg), float(speed_mps), float(own_e), float(own_n), _f(te), _f(tn),
                                        _f(cog_deg), _f(sog), _f(radius))
    if not len(te):
        return np.full(np.shape(headings_deg), np.inf)
    from usv_guidance.colregs import cpa_tcpa

    rad = np.radians(headings_deg)[None, :]
    t_cog = np.radians(cog_deg)[:, None]
    t_sog = sog[:, None]
    rx, ry = te[:, None] - own_e, tn[:, None] - own_n
    cpa, _ = cpa_tcpa(rx, ry, t_sog * np.sin(t_cog) - speed_mps * np.sin(rad),
                      t_sog * np.cos(t_cog) - speed_mps * np.cos(rad))
    return (cpa - radius[:, None]).min(axis=0)


def distinct_courses(raw_deg):
    """The courses ``raw_deg`` [C] (any angle) in [0, 360), in order, each dropped that lies within
    half a degree of one already kept (``prediction.make_candidates``)."""
    if not _reference:
        return _compiled().distinct_courses(_f(raw_deg))
    heads: list[float] = []
    for h in np.asarray(raw_deg, dtype=float).tolist():
        h = h % 360.0
        for k in heads:
            if abs((h - k + 180.0) % 360.0 - 180.0) <= 0.5:
                break
        else:
            heads.append(h)
    return np.array(heads)

# --- the chart: distance to the nearest rock, and straight segments through the cells -----------
FAR_OVERESTIMATE_CELLS = 1.5 * math.sqrt(2.0)   # the most the far-field distance can overestimate


def proven_clearance(d, r: float):
    """The rock-free radius that a distance ``d`` from ``obstacle_distance`` (exact within ``r``
    cells, beyond it an upper bound) proves: ``d`` itself within ``r``, else the far-field
    distance less the most it can overestimate (``OccupancyGrid.obstacle_clearance_cells``
    says why), never less than ``r``. The twin states it in ``candidate_ring``."""
    return np.where(d > r, np.maximum(r, d - FAR_OVERESTIMATE_CELLS), d)


def nearest_square_point(fx, fy, nx, ny):
    """The point (cell coordinates) of the square of the occupied cell ``nx``/``ny`` [W, H] names
    for each query point's cell (the distance transform's nearest), nearest to the point; points
    off the grid take the nearest edge cell's (NumPy only: the compiled ``obstacle_distance``
    does this per point)."""
    w, h = nx.shape
    with np.errstate(invalid="ignore"):   # a NaN's cell is the least int64, clipped to 0 (as the twin)
        ix = np.minimum(np.maximum(np.floor(fx).astype(int), 0), w - 1)
        iy = np.minimum(np.maximum(np.floor(fy).astype(int), 0), h - 1)
    ox, oy = nx[ix, iy], ny[ix, iy]
    return np.minimum(np.maximum(fx, ox), ox + 1), np.minimum(np.maximum(fy, oy), oy + 1)


def obstacle_distance(fx, fy, nx, ny, pad, r: int):
    """Distance (cells) from the points ``fx``/``fy`` [P] to the nearest occupied square: exact
    within ``r`` cells (a scan of the (2r + 1)^2 window in ``pad``, the occupancy padded by r
    free cells), beyond it the distance to the square of the occupied cell ``nx``/``ny`` [W, H]
    (the distance transform's nearest to each cell) -- ``OccupancyGrid.obstacle_distance_cells``
    says why that is an upper bound and by how much."""
    if not _reference:
        return _compiled().obstacle_distance(_f(fx), _f(fy), _i(nx), _i(ny), _b(pad), int(r))
    ox, oy = nearest_square_point(fx, fy, nx, ny)
    with np.errstate(invalid="ignore"):
        far = np.hypot(fx - ox, fy - oy)
    if r <= 0:
        return far
    # only points with far < r + 2.13 can have an obstacle within r
    near_mask = far < r + FAR_OVERESTIMATE_CELLS + 1e-9
    if not near_mask.any():
        return far
    offs = np.arange(-r, r + 1)
    ddx, ddy = (a.ravel()[None, :] for a in np.meshgrid(offs, offs, indexing="ij"))
    px = fx[near_mask][:, None]
    py = fy[near_mask][:, None]
    cx = np.floor(px).astype(int) + ddx
    cy = np.floor(py).astype(int) + ddy
    # cells off the grid fall in the padding (never occupied); clip keeps far-off points legal
    occ = pad[np.minimum(np.maximum(cx + r, 0), pad.shape[0] - 1), np.minimum(np.maximum(cy + r, 0), pad.shape[1] - 1)]
    dx = np.maximum(np.abs(px - (cx + 0.5)) - 0.5, 0.0)
    dy = np.maximum(np.abs(py - (cy + 0.5)) - 0.5, 0.0)
    d2 = np.where(occ, dx * dx + dy * dy, np.inf).min(axis=1)
    result = far.copy()
    result[near_mask] = np.minimum(np.sqrt(d2), result[near_mask])
    return result



def on_rocks(occ, east, north, origin_m, cell_m: float):
    """[P] True where the world point ``east``/``north`` [P] lies in an occupied cell of ``occ``
    (its origin and cell size); a point off the chart lies in free water
    (``OccupancyGrid.is_occupied``)."""
    if not _reference:
        return _compiled().on_rocks(_b(occ), _f(east), _f(north), float(origin_m[0]), float(origin_m[1]), float(cell_m))
    w, h = occ.shape
    with np.errstate(invalid="ignore"):   # NaN and inf: the least int64, off the chart
        ix = np.floor((east - origin_m[0]) / cell_m).astype(int)
        iy = np.floor((north - origin_m[1]) / cell_m).astype(int)
    inside = (ix >= 0) & (ix < w) & (iy >= 0) & (iy < h)
    return occ[np.clip(ix, 0, w - 1), np.clip(iy, 0, h - 1)] & inside


def first_off_water(occ, east, north, kk: int, origin_m, cell_m: float):
    """[C] the first of the samples ``east``/``north`` [C, K] (world metres; only the first ``kk``)
    of each track that lies on a rock or off the chart (``occ``, its origin and cell size), -1
    where none does (``prediction.predict``'s grounding time)."""
    kk = min(int(kk), east.shape[1])
    if not _reference:
        return _compiled().first_off_water(_b(occ), _f(east), _f(north), kk, float(origin_m[0]), float(origin_m[1]),
                                           float(cell_m))
    w, h = occ.shape
    fx, fy = (east[:, :kk] - origin_m[0]) / cell_m, (north[:, :kk] - origin_m[1]) / cell_m
    on = (fx >= 0) & (fx < w) & (fy >= 0) & (fy < h)
    with np.errstate(invalid="ignore"):
        ix = np.clip(np.floor(fx).astype(int), 0, w - 1)
        iy = np.clip(np.floor(fy).astype(int), 0, h - 1)
    bad = ~on | (occ[ix, iy] & on)
    return np.where(bad.any(axis=1), np.argmax(bad, axis=1), -1)


def lsda_potential(fx, fy, gx: float, gy: float, nx, ny, pad, r: int, rocks: bool, xi: float, eta: float,
                   rho0: float):
    """Eq. (10) without vessels or a virtual term at the points ``fx``/``fy`` [P] (cells) for a goal
    at (``gx``, ``gy``): Eq. (4)'s attraction plus Eq. (12)'s goal-weighted repulsion of the
    nearest rock (``obstacle_distance``; none when ``rocks`` is False: beyond every rock's
    influence, or a chart without rocks)."""
    if not _reference:
        return _compiled().lsda_potential(_f(fx), _f(fy), float(gx), float(gy), _i(nx), _i(ny), _b(pad), int(r), bool(rocks), float(xi),
                                          float(eta), float(rho0))
    from usv_guidance.fields import attractive_potential, goal_weighted_repulsive_potential, lsda_total_potential

    rho_goal = np.hypot(fx - gx, fy - gy)
    rho_obs = obstacle_distance(fx, fy, nx, ny, pad, r) if rocks else np.full(fx.shape, np.inf)
    u_att = attractive_potential(rho_goal, xi)
    u_rep = goal_weighted_repulsive_potential(rho_obs, rho_goal, rho0, eta)
    return lsda_total_potential(u_att, u_rep, 0.0)


def candidate_ring(px: float, py: float, gx: float, gy: float, heading_deg: float, goal_bearing_deg: float,
                   base_headings, base_sin, base_cos, radius: float, occ, nx, ny, pad, r: int, potential: bool,
                   xi: float, eta: float, rho0: float):
    """The candidate ring of ``planners.base.Planner.ring`` around the own ship at (``px``, ``py``)
    (cells), in one pass: the fixed directions ``base_headings`` (their ``base_sin``/``base_cos``)
    then the present heading and the bearing to the goal (``gx``, ``gy``), ``radius`` cells
    out (the goal itself in the last slot when it lies within the ring); the rock-free radius
    round her (``OccupancyGrid.obstacle_clearance_cells`` with ``r``, the exact window);
    which segments to the points are free (all of them when that radius holds the ring on
    the grid, else ``segments_free``); and with ``potential``, Eq. (10) without vessels
    (``lsda_potential``: Table 2's ``xi``, ``eta``, ``rho0``) at every point and then at the
    own ship, the rocks' term skipped where the clearance exceeds radius + rho0.
    Returns (headings, fx, fy, free, clearance, u), u empty without ``potential``."""
    if not (math.isfinite(px) and math.isfinite(py)):
        raise ValueError(f"the own ship's position is not finite (cell {px}, {py})")
    if not _reference:
        h, fx, fy, free, clearance, u = _compiled().candidate_ring(
            float(px), float(py), float(gx), float(gy), float(heading_deg), float(goal_bearing_deg),
            _f(base_headings), _f(base_sin), _f(base_cos), float(radius), _b(occ), _i(nx), _i(ny), _b(pad), int(r),
            bool(potential), float(xi), float(eta), float(rho0))
        return h, fx, fy, free, float(clearance), u
    headings = np.concatenate([base_headings, [heading_deg, goal_bearing_deg]])
    extra = [math.radians(heading_deg), math.radians(goal_bearing_deg)]
    sin = np.concatenate([base_sin, [math.sin(a) for a in extra]])
    cos = np.concatenate([base_cos, [math.cos(a) for a in extra]])
    fx = px + radius * sin
    fy = py + radius * cos
    if math.hypot(gx - px, gy - py) <= radius:  # the goal itself is a candidate
        fx[-1], fy[-1] = float(gx), float(gy)
    rocks = nx.size > 0
    d = float(obstacle_distance(np.array([float(px)]), np.array([float(py)]), nx, ny, pad, r)[0]) if rocks else math.inf
    clearance = float(proven_clearance(d, float(r)))
    w, h = occ.shape
    if clearance > radius and radius <= px < w - radius and radius <= py < h - radius:
        free = np.ones(fx.shape, dtype=bool)   # open water: every candidate segment is free
    else:
        free = segments_free(occ, float(px), float(py), fx, fy, False)
    u = np.empty(0)
    if potential:
        near = rocks and not clearance > radius + rho0   # beyond every rock's influence: no query
        u = lsda_potential(np.append(fx, px), np.append(fy, py), gx, gy, nx, ny, pad, r, near, xi, eta, rho0)
    return headings, fx, fy, free, clearance, u


def pick_descent(free, u_end, u_now: float, headings_deg, own_heading_deg: float, mask=None) -> int | None:
    """The steepest-descent candidate, of those that achieve 90 % of the best decrease the one
    nearest the present heading (``planners.base.Planner.pick_descent``); None when no free
    candidate (within ``mask``) lies lower than ``u_now``."""
    if not _reference:
        k = _compiled().pick_descent(_b(free), _f(u_end), float(u_now), _f(headings_deg), float(own_heading_deg),
                                     _b(free if mask is None else mask))
        return None if k < 0 else int(k)
    from usv_guidance.geometry import wrap_deg_180

    ok = free & (u_end < u_now)
    if mask is not None:
        ok &= mask
    if not ok.any():
        return None
    dec = np.where(ok, u_now - u_end, -np.inf)
    good = ok & (dec >= 0.9 * dec.max())
    turn = np.where(good, np.abs(wrap_deg_180(headings_deg - own_heading_deg)), np.inf)
    return int(np.argmin(turn))


def pairs_closest_approach(b_east, b_north, a_east, a_north, i, j, dt_s: float):
    """Closest approach within one step of each pair ``i``[P], ``j``[P] of vessels moving in
    straight lines from (``b_east``, ``b_north``) to (``a_east``, ``a_north``) ([n] each) in
    ``dt_s``: separation [P], time into the step [P], and (east, north) of vessel i and of vessel
    j there ([P] each): ``sim.metrics.steps_closest_approach``."""
    if not _reference:
        return _compiled().pairs_closest_approach(_f(b_east), _f(b_north), _f(a_east), _f(a_north), _i(i), _i(j),
                                                  float(dt_s))
    from usv_guidance.colregs import cpa_tcpa

    a0x, a0y, a1x, a1y = b_east[i], b_north[i], a_east[i], a_north[i]
    b0x, b0y, b1x, b1y = b_east[j], b_north[j], a_east[j], a_north[j]
    rx, ry = b0x - a0x, b0y - a0y
    vx = ((b1x - b0x) - (a1x - a0x)) / dt_s
    vy = ((b1y - b0y) - (a1y - a0y)) / dt_s
    sep, tc = cpa_tcpa(rx, ry, vx, vy, horizon_s=dt_s)
    f = np.minimum(np.maximum(tc, 0.0), dt_s) / dt_s
    return (np.atleast_1d(sep), np.atleast_1d(f * dt_s), np.atleast_1d(a0x + (a1x - a0x) * f),
            np.atleast_1d(a0y + (a1y - a0y) * f), np.atleast_1d(b0x + (b1x - b0x) * f), np.atleast_1d(b0y + (b1y - b0y) * f))


def segments_free(occ, fx0: float, fy0: float, fx1, fy1, allow_off_grid: bool):
    """[S] True where the segment from (fx0, fy0) to (fx1, fy1) [S] (cell coordinates) touches
    no occupied cell of ``occ`` (and, unless ``allow_off_grid``, stays on it): each segment
    sampled at most half a cell apart, and at a diagonal step between samples the side cell it
    really crosses (both at a corner) -- ``OccupancyGrid.segments_free_cells``."""
    length = np.hypot(fx1 - fx0, fy1 - fy0)
    n = max(2, int(math.ceil(float(length.max(initial=0.0)) / 0.5)) + 1)
    t = np.linspace(0.0, 1.0, n)
    if not _reference:
        return _compiled().segments_free(_b(occ), float(fx0), float(fy0), _f(fx1), _f(fy1), bool(allow_off_grid), _f(t))
    width, height = occ.shape
    t = t[None, :]
    sx = fx0 + (fx1[:, None] - fx0) * t
    sy = fy0 + (fy1[:, None] - fy0) * t
    ix = np.floor(sx).astype(int)
    iy = np.floor(sy).astype(int)
    inside = (ix >= 0) & (ix < width) & (iy >= 0) & (iy < height)
    cx = np.clip(ix, 0, width - 1)
    cy = np.clip(iy, 0, height - 1)
    blocked = (occ[cx, cy] & inside).any(axis=1)
    # diagonal steps between consecutive samples: which side cell is crossed?
    ax, ay, bx, by = ix[:, :-1], iy[:, :-1], ix[:, 1:], iy[:, 1:]
    diag = (ax != bx) & (ay != by)
    if diag.any():
        px, py, qx, qy = sx[:, :-1], sy[:, :-1], sx[:, 1:], sy[:, 1:]
        border_x = np.maximum(ax, bx).astype(float)
        border_y = np.maximum(ay, by).astype(float)
        with np.errstate(divide="ignore", invalid="ignore"):
            tx = (border_x - px) / (qx - px)
            ty = (border_y - py) / (qy - py)
        x_first = diag & (tx <= ty + 1e-12)   # crosses the vertical border first: cell (bx, ay)
        y_first = diag & (ty <= tx + 1e-12)   # crosses the horizontal border first: cell (ax, by)
        for sel, gx, gy in ((x_first, bx, ay), (y_first, ax, by)):
            ok = sel & (gx >= 0) & (gx < width) & (gy >= 0) & (gy < height)
            hit = np.zeros_like(ok)
            hit[ok] = occ[gx[ok], gy[ok]]
            blocked |= hit.any(axis=1)
            if not allow_off_grid:
                blocked |= (sel & ~ok).any(axis=1)
    if not allow_off_grid:
        blocked |= ~inside.all(axis=1)
    return ~blocked
