"""The planner's inner loops, compiled (numba): one definition each.

The decision layer scores every candidate manoeuvre against every target over a predicted
horizon: arrays of candidates x targets x samples (54 x 20 x 240 in a busy meeting). Each
kernel makes one pass with no temporaries. The functions here are the typed doors to them:
they hand numba C-ordered float64 (bool, integer) arrays, so that a read-only view or a
strided slice is never a new compilation at sea, and unpack what the loops return.

The loops live in this package's modules, one per domain: ``approach`` (closest approach,
CPA/TCPA, the encounter screens, the collision-risk cost), ``tracks`` (predicted tracks, the
way back), ``cells`` (the chart's cells: rocks, Eq. (10) without vessels, segments) and
``numeric`` (NumPy's own rules for one value where a decision depends on them: its pairwise
summation, np.minimum's and np.mod's treatment of NaN and -0.0, a stable argsort). They are
leaves: arrays and numbers in, arrays out, nothing of the domain imported.

The uncompiled path is the same source run as Python: ``NUMBA_DISABLE_JIT=1`` in the
environment (``tests/test_kernels_uncompiled.py`` runs recorded passages both ways). numba
itself is imported at the first call, not with the package (it costs a few tenths of a
second; ``usv-guidance --help`` must not pay them); each kernel is compiled once and cached
on disk, and ``usv_guidance.warm.warm()`` does both ahead of a control loop.

Angles from ``atan2`` are the C library's (``math.atan2``; ``geometry.atan2_deg`` for
arrays): NumPy's ``arctan2`` is another routine on CPUs with AVX-512, so a decision taken
with it would depend on the machine.
"""

from __future__ import annotations

import math
import types

import numpy as np

from usv_guidance.kernels.constants import FAR_OVERESTIMATE_CELLS, SURELY  # noqa: F401 (SURELY re-exported)

_jit = None   # the compiled modules' kernels, once imported


def _fs(arrays) -> tuple:
    """``_f`` of each array of a group, as a tuple (spelled out: a generator costs a microsecond)."""
    return tuple(map(_f, arrays))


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
    """The kernels of this package's modules, by name (imports numba on the first call)."""
    global _jit
    if _jit is None:
        from usv_guidance.kernels import approach, cells, segments, tracks

        names = {}
        for module in (approach, cells, segments, tracks):
            names.update({k: v for k, v in vars(module).items() if not k.startswith("_") and callable(v)
                          and getattr(v, "__module__", "") == module.__name__})
        _jit = types.SimpleNamespace(**names)
    return _jit


def candidates_approach(own: tuple, headings_deg, speeds_mps, cap, hull: tuple, horizon_s: float, targets: tuple,
                        safe_distance_m: float):
    """Every candidate's closest approach to every target sailing straight on, in closed form
    (``segments``): C candidates (courses ``headings_deg``, speeds ``speeds_mps``, travel caps
    ``cap`` [C]) flown from ``own`` (e0, n0, head_deg, v0) with ``hull`` (turn_rate_deg_s,
    accel_mps2) over ``horizon_s``, against N ``targets`` (te, tn, cog_deg, sog, radius [N]).
    Returns ``cpa`` [C, N] (to the hull's edge), ``tcpa`` [C, N], the own ship's position
    relative to each there (``rel_e``, ``rel_n``) [C, N], the intrusion [C, N] (the horizon's
    mean of max(0, 1 - (range - radius) / m); None when ``safe_distance_m`` is 0) and the present
    range [N] (to the hull's edge). The present range counts too: a target already at her
    closest has tcpa 0."""
    e0, n0, head_deg, v0 = own
    turn_rate_deg_s, accel_mps2 = hull
    cpa, tcpa, rel_e, rel_n, intrusion, now = _compiled().candidates_approach(
        (float(e0), float(n0), float(head_deg), float(v0)), _f(headings_deg), _f(speeds_mps), _f(cap),
        (float(turn_rate_deg_s), float(accel_mps2)), float(horizon_s), _fs(targets), float(safe_distance_m))
    return cpa, tcpa, rel_e, rel_n, intrusion if safe_distance_m else None, now


def candidate_segments(own: tuple, headings_deg, speeds_mps, cap, hull: tuple, horizon_s: float):
    """The candidates' paths as ``segments.candidate_segments`` gives them: start times, start
    positions east and north, velocities east and north [C, S] and the count of each [C]."""
    e0, n0, head_deg, v0 = own
    turn_rate_deg_s, accel_mps2 = hull
    return _compiled().candidate_segments(float(e0), float(n0), float(head_deg), float(v0), _f(headings_deg),
                                          _f(speeds_mps), _f(cap), float(turn_rate_deg_s), float(accel_mps2),
                                          float(horizon_s))


def chord_error_bound_m(v0: float, speeds_mps, hull: tuple):
    """[C] the most each candidate's chords stray from her exact path (``segments``)."""
    turn_rate_deg_s, accel_mps2 = hull
    return _compiled().chord_error_bound_m(float(v0), _f(speeds_mps), float(turn_rate_deg_s), float(accel_mps2))


def escape_ranges(own: tuple, alterations_deg, hull: tuple, horizon_s: float, targets: tuple):
    """[A, N] ``kinematics.escape_ranges_m`` in one call: the least range (to each hull's edge, now
    included) to N straight-sailing targets (``targets``: te, tn, cog_deg, sog, radius [N]) of
    each of A full alterations ``alterations_deg`` [A] off her heading, flown from ``own`` (e0,
    n0, head_deg, v0) with ``hull`` (turn_rate_deg_s, accel_mps2) (``candidates_approach``, no
    cap)."""
    e0, n0, head_deg, v0 = own
    turn_rate_deg_s, accel_mps2 = hull
    return _compiled().escape_ranges((float(e0), float(n0), float(head_deg), float(v0)), _f(alterations_deg),
                                     (float(turn_rate_deg_s), float(accel_mps2)), float(horizon_s), _fs(targets))


def way_back_inputs(meetings: tuple, candidates: tuple, traffic: tuple, waits, goal_m, scalars: tuple) -> tuple:
    """The way back's inputs but the candidates' rows, converted and packed once per decision for
    ``way_back_waits``: the ``meetings`` (index, beam, no_port, ref_deg [M]), the ``candidates``
    (courses and speeds [C], predicted tracks east and north [C, K'], closest approaches' times
    [C, N]), the ``traffic`` (te, tn, cog_deg, sog, radius, lying [N]), ``waits``, the goal
    (gx, gy) and ``scalars``: (h, m, cruise, turn_rate_deg_s, accel_mps2, port_tol_deg,
    range_clear_m, cpa_clear_m, k)."""
    index, beam, no_port, ref_deg = meetings
    te, tn, cog_deg, sog, radius, lying = traffic
    h, m, cruise, turn_rate_deg_s, accel_mps2, port_tol_deg, range_clear_m, cpa_clear_m, k = scalars
    return ((_i(index), _b(beam), _b(no_port), _f(ref_deg)), _fs(candidates),
            (_f(te), _f(tn), _f(cog_deg), _f(sog), _f(radius), _b(lying)), _f(waits),
            (float(goal_m[0]), float(goal_m[1]), float(h), float(m), float(cruise), float(turn_rate_deg_s),
             float(accel_mps2), float(port_tol_deg), float(range_clear_m), float(cpa_clear_m)), int(k))


def way_back_waits(rows, inputs: tuple):
    """[R] the way back's wait (``behaviours.way_back.WayBack.cost_for``) for the candidates ``rows``
    [R] (``inputs`` from ``way_back_inputs``; indices into ``head_deg``/``speed_mps`` [C] and their predicted tracks ``pred_east``/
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
    return _compiled().way_back_waits(_i(rows), *inputs)


def collision_cost(cpa, tcpa, range_m, w, intrusion, horizon_s: float, m: float, margins: tuple, weights: tuple):
    """[C] the safety behaviour's collision-risk cost (``behaviours.collision_risk.CollisionRisk``, whose
    docstring gives the terms) of C candidates against N targets: closest approaches ``cpa``
    [C, N] at ``tcpa`` [C, N], present ranges ``range_m`` [N], weights ``w`` [C, N] and the
    ``intrusion`` [C, N] (or None: none), for a safe distance ``m``; ``margins``: (risk,
    clear_cpa) multiples of m (``margins.SafetyMargins``); ``weights``: (w_risk, w_near, w_under,
    w_collision, w_depth, w_intrusion); floats, both."""
    none = intrusion is None
    return _compiled().collision_cost(_f(cpa), _f(tcpa), _f(range_m), _f(w), _f(cpa if none else intrusion), none,
                                      float(horizon_s), float(m), margins, weights)


def turn_tracks(e0, n0, head_deg, delta_deg, v0, dv, cap, turn_rate_deg_s: float, accel_mps2: float, t_mid, dt: float,
                capped: bool):
    """Tracks of N vessels [N] from (``e0``, ``n0``) on ``head_deg``, each turning by ``delta_deg``
    at ``turn_rate_deg_s`` and changing speed from ``v0`` by ``dv`` at ``accel_mps2``, sampled
    at the mid-step times ``t_mid`` [K] (steps of ``dt``); with ``capped``, each stops once it
    has travelled ``cap``. Returns east, north [N, K] (the end of each step) and ``under_way``
    [N, K] (not yet at the cap when the step began). ``kinematics.predict_tracks`` and the
    way back (``behaviours.way_back``) both fly their manoeuvres with it."""
    return _compiled().turn_tracks(_f(e0), _f(n0), _f(head_deg), _f(delta_deg), _f(v0), _f(dv), _f(cap),
                                   float(turn_rate_deg_s), float(accel_mps2), _f(t_mid), float(dt), bool(capped))


def candidate_tracks(e0: float, n0: float, head_deg: float, v0: float, headings_deg, speeds_mps, cap,
                     turn_rate_deg_s: float, accel_mps2: float, horizon_s: float, samples: int):
    """``kinematics.predict_tracks``: C courses and speeds ``headings_deg``/``speeds_mps`` [C]
    flown from one state (``e0``, ``n0``, ``head_deg``, ``v0``), each turned the short way
    (``geometry.turn_deg``) at ``turn_rate_deg_s`` and reached at ``accel_mps2``, travelling at
    most ``cap`` [C] (inf: no cap), at ``samples`` times over ``horizon_s`` (``turn_tracks``).
    Returns t [K], east [C, K], north [C, K]."""
    return _compiled().candidate_tracks(float(e0), float(n0), float(head_deg), float(v0), _f(headings_deg),
                                        _f(speeds_mps), _f(cap), float(turn_rate_deg_s), float(accel_mps2),
                                        float(horizon_s), int(samples))


def target_geometry(te, tn, cog_deg, sog, radius, e0: float, n0: float, ove: float, ovn: float, t_stop_s: float):
    """Range, closest approach (both to the edge of each hull, ``radius``), its signed time and
    the closing speed of N targets (arrays [N]: position, course, speed) from an own ship at
    (``e0``, ``n0``) sailing (``ove``, ``ovn``) until ``t_stop_s`` and lying stopped after it
    (at her waypoint; ``inf``: she sails on)."""
    return _compiled().target_geometry(_f(te), _f(tn), _f(cog_deg), _f(sog), _f(radius), float(e0), float(n0), float(ove),
                                       float(ovn), float(t_stop_s))


def maybe_within(te, tn, e0: float, n0: float, reach):
    """The indices of the points (``te``, ``tn``) [N] whose square of the range from (``e0``,
    ``n0``) is not above ``reach``'s square x ``SURELY`` (``reach`` [N], or [1] for all): every
    point whose range (hypot) is under the reach is among them (``traffic.Traffic.within``
    decides those few by hypot). A square past 1e308 is inf; a NaN is out."""
    return _compiled().maybe_within(_f(te), _f(tn), float(e0), float(n0), _f(reach))


def trigger_screen(te, tn, sog, e0: float, n0: float, v0: float, m: float, horizon_s: float):
    """[N] True for the targets at (``te``, ``tn``) [N] making ``sog`` [N] that lie inside Eq. (14)'s
    trigger range from (``e0``, ``n0``) even on a collision course: the range (hypot) under
    ``m + max(v0, v0 + sog) * horizon_s`` (``encounters.trigger_range_m``; a NaN of either
    speed is no reach) -- the encounter book's first cut of every target, every step."""
    return _compiled().trigger_screen(_f(te), _f(tn), _f(sog), float(e0), float(n0), float(v0), float(m),
                                      float(horizon_s))


def encounter_screen(targets: tuple, own: tuple, planned: tuple | None, m: float, horizon_s: float):
    """The encounter book's look at N targets (``encounters.EncounterBook.update``): their range,
    closest approach, its time and closing speed from the own ship (``target_geometry``; ``targets``:
    te, tn, cog_deg, sog, radius [N]; ``own``: at (e0, n0) with velocity (ove, ovn), stopping at
    t_stop_s, speed v_own), and which of them Eq. (14) puts in reach of an encounter (closest
    approach under ``m``, ahead, and within the trigger range ``m + max(v, closing) *
    horizon_s``). With ``planned`` (pve, pvn, p_t_stop_s, v_planned: the course she is about to
    take; None: none), the same from it: a target in reach there only is in reach too, with
    that course's closest approach, time and closing speed. Returns range, cpa, tcpa, closing
    [N], ``look`` [N] and ``use`` [N] (in reach on the planned course only)."""
    course = (0.0, 0.0, 0.0, 0.0) if planned is None else planned
    return _compiled().encounter_screen(_fs(targets), own,
                                        planned is not None, course, float(m), float(horizon_s))


def headings_cpa(headings_deg, speed_mps: float, own_e: float, own_n: float, te, tn, cog_deg, sog, radius):
    """[H] the closest approach (``colregs.cpa_tcpa``, to the edge of each hull ``radius``) to the
    nearest of N targets (arrays [N]: position, course, speed) if the own ship, at (``own_e``,
    ``own_n``), sails each of the H ``headings_deg`` at ``speed_mps``; inf with no target."""
    return _compiled().headings_cpa(_f(headings_deg), float(speed_mps), float(own_e), float(own_n), _f(te), _f(tn),
                                    _f(cog_deg), _f(sog), _f(radius))


def distinct_courses(raw_deg):
    """The courses ``raw_deg`` [C] (any angle) in [0, 360), in order, each dropped that lies within
    half a degree of one already kept (``prediction.make_candidates``)."""
    return _compiled().distinct_courses(_f(raw_deg))

# --- the chart: distance to the nearest rock, and straight segments through the cells -----------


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
    return _compiled().obstacle_distance(_f(fx), _f(fy), _i(nx), _i(ny), _b(pad), int(r))



def on_rocks(occ, east, north, origin_m, cell_m: float):
    """[P] True where the world point ``east``/``north`` [P] lies in an occupied cell of ``occ``
    (its origin and cell size); a point off the chart lies in free water
    (``OccupancyGrid.is_occupied``)."""
    return _compiled().on_rocks(_b(occ), _f(east), _f(north), float(origin_m[0]), float(origin_m[1]), float(cell_m))


def first_off_water(occ, east, north, kk: int, origin_m, cell_m: float):
    """[C] the first of the samples ``east``/``north`` [C, K] (world metres; only the first ``kk``)
    of each track that lies on a rock or off the chart (``occ``, its origin and cell size), -1
    where none does (``prediction.predict``'s grounding time)."""
    kk = min(int(kk), east.shape[1])
    return _compiled().first_off_water(_b(occ), _f(east), _f(north), kk, float(origin_m[0]), float(origin_m[1]),
                                       float(cell_m))


def lsda_potential(fx, fy, gx: float, gy: float, nx, ny, pad, r: int, rocks: bool, xi: float, eta: float,
                   rho0: float):
    """Eq. (10) without vessels or a virtual term at the points ``fx``/``fy`` [P] (cells) for a goal
    at (``gx``, ``gy``): Eq. (4)'s attraction plus Eq. (12)'s goal-weighted repulsion of the
    nearest rock (``obstacle_distance``; none when ``rocks`` is False: beyond every rock's
    influence, or a chart without rocks)."""
    return _compiled().lsda_potential(_f(fx), _f(fy), float(gx), float(gy), _i(nx), _i(ny), _b(pad), int(r), bool(rocks), float(xi),
                                      float(eta), float(rho0))


def candidate_ring(at: tuple, goal: tuple, heading_deg: float, goal_bearing_deg: float, base: tuple, radius: float,
                   chart: tuple, r: int, potential: bool, field: tuple):
    """The candidate ring of ``planners.base.Planner.ring`` around the own ship ``at`` (px, py)
    (cells), in one pass: the fixed directions ``base`` (headings, their sines, cosines: C-ordered
    float64 arrays, as ``Planner`` keeps them) then
    the present heading and the bearing to the ``goal`` (gx, gy), ``radius`` cells
    out (the goal itself in the last slot when it lies within the ring); the rock-free radius
    round her (``OccupancyGrid.obstacle_clearance_cells`` with ``r``, the exact window);
    which segments to the points are free (all of them when that radius holds the ring on
    the grid, else ``segments_free``; ``chart``: occ, nx, ny, pad as ``obstacle_distance`` takes
    them); and with ``potential``, Eq. (10) without vessels (``lsda_potential``: Table 2's
    ``field`` (xi, eta, rho0), floats) at every point and then at the own ship, the rocks' term skipped
    where the clearance exceeds radius + rho0.
    Returns (headings, fx, fy, free, clearance, u), u empty without ``potential``."""
    px, py = at
    if not (math.isfinite(px) and math.isfinite(py)):
        raise ValueError(f"the own ship's position is not finite (cell {px}, {py})")
    occ, nx, ny, pad = chart
    h, fx, fy, free, clearance, u = _compiled().candidate_ring(
        (float(px), float(py)), (float(goal[0]), float(goal[1])), float(heading_deg), float(goal_bearing_deg),
        base, float(radius), (_b(occ), _i(nx), _i(ny), _b(pad)), int(r), bool(potential), field)
    return h, fx, fy, free, float(clearance), u


def pick_descent(free, u_end, u_now: float, headings_deg, own_heading_deg: float, mask=None) -> int | None:
    """The steepest-descent candidate, of those that achieve 90 % of the best decrease the one
    nearest the present heading (``planners.base.Planner.pick_descent``); None when no free
    candidate (within ``mask``) lies lower than ``u_now``."""
    k = _compiled().pick_descent(_b(free), _f(u_end), float(u_now), _f(headings_deg), float(own_heading_deg),
                                 _b(free if mask is None else mask))
    return None if k < 0 else int(k)


def pairs_closest_approach(b_east, b_north, a_east, a_north, i, j, dt_s: float):
    """Closest approach within one step of each pair ``i``[P], ``j``[P] of vessels moving in
    straight lines from (``b_east``, ``b_north``) to (``a_east``, ``a_north``) ([n] each) in
    ``dt_s``: separation [P], time into the step [P], and (east, north) of vessel i and of vessel
    j there ([P] each): ``sim.metrics.steps_closest_approach``."""
    return _compiled().pairs_closest_approach(_f(b_east), _f(b_north), _f(a_east), _f(a_north), _i(i), _i(j),
                                              float(dt_s))


def segments_free(occ, fx0: float, fy0: float, fx1, fy1, allow_off_grid: bool):
    """[S] True where the segment from (fx0, fy0) to (fx1, fy1) [S] (cell coordinates) touches
    no occupied cell of ``occ`` (and, unless ``allow_off_grid``, stays on it): each segment
    sampled at most half a cell apart, and at a diagonal step between samples the side cell it
    really crosses (both at a corner) -- ``OccupancyGrid.segments_free_cells``."""
    length = np.hypot(fx1 - fx0, fy1 - fy0)
    n = max(2, int(math.ceil(float(length.max(initial=0.0)) / 0.5)) + 1)
    t = np.linspace(0.0, 1.0, n)
    return _compiled().segments_free(_b(occ), float(fx0), float(fy0), _f(fx1), _f(fy1), bool(allow_off_grid), _f(t))
