"""The prediction in closed form: each candidate's path as straight segments, and per segment
and target the closest approach and the time inside the safe distance, solved exactly.

The own ship's motion is the planner's model (``kinematics.candidate_tracks``'s): she turns the
short way to the candidate's course at her full turn rate and changes speed at her acceleration
limit, both from now, and stops where her travel reaches the cap (the waypoint). Its exact
positions at the breakpoints -- the end of the turn, of the change of speed, the stop, the
horizon, and the chords' ends -- come from the integrals of that motion; between two
breakpoints she is taken to move at constant velocity along the chord. The error of a chord
is bounded and stated:

* a turn is cut into chords of at most ``TURN_CHORD_DEG``: a chord of angle phi on a circle of
  radius R = v / omega strays at most R (1 - cos(phi / 2)) from the arc, which is 0.86 % of
  the turning radius for 15 deg (1.3 m for a ship of 10 kn at 2 deg/s, 5 cm for a USV of
  4 kn at 20 deg/s);
* a change of speed is cut into ``ACCEL_PIECES`` pieces: at a constant acceleration a over a
  piece of length T, the constant-velocity chord strays at most a T^2 / 8 along the track,
  which is |dv| T_acc / (8 ACCEL_PIECES^2), 1/128 of |dv| T_acc for 4 pieces.

``chord_error_bound_m`` returns the sum, and the property test (tests/test_segments.py) holds
the closed form to it against dense sampling of the exact motion.

Each target sails straight on, so on one segment the relative position is linear in time,
r(tau) = r0 + w tau, and the range's square a quadratic, A tau^2 + B tau + C: the least range
on the segment is at tau* = -r0.w / |w|^2 clamped to the segment, and the time inside the safe
distance m (plus the hull's radius) is where the quadratic is under (m + r)^2. The intrusion,
the horizon's mean of max(0, 1 - (range - r) / m), is the integral of that over the inside
interval, and the integral of a range, sqrt(A) * integral sqrt(u^2 + q^2) du, is
(u sqrt(u^2 + q^2) + q^2 asinh(u / q)) / 2: no sampling anywhere.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from usv_guidance.kernels.numeric import _turn_deg

#: the longest chord of a turn, in degrees of heading (error R (1 - cos(phi / 2)) = 0.86 % of R)
TURN_CHORD_DEG = 15.0
#: pieces a change of speed is cut into (error |dv| T_acc / (8 ACCEL_PIECES^2) along the track)
ACCEL_PIECES = 4
#: the most segments a path can have: every chord of a reversal, every piece of a change of
#: speed, the stop and the rest of the horizon
MAX_SEGMENTS = int(math.ceil(180.0 / TURN_CHORD_DEG)) + ACCEL_PIECES + 3
#: a relative speed under this (m/s) is no relative motion: the range is constant on the segment
_STILL_MPS = 1e-6
#: a turn of less than this (rad) over a segment is flown as a straight line at its mid heading
_STRAIGHT_RAD = 1e-6


@numba.njit(cache=True, nogil=True, inline="always")
def _displacement(ha, omega, va, alpha, d):
    """(east, north) travelled in ``d`` seconds from heading ``ha`` (rad) turning at ``omega``
    (rad/s, + = starboard) with speed ``va`` changing at ``alpha`` (m/s^2): the integrals of
    (va + alpha u) (sin, cos)(ha + omega u) over [0, d]."""
    if abs(omega * d) < _STRAIGHT_RAD:
        hm = ha + 0.5 * omega * d
        s = va * d + 0.5 * alpha * d * d
        return s * math.sin(hm), s * math.cos(hm)
    hb = ha + omega * d
    sa, ca, sb, cb = math.sin(ha), math.cos(ha), math.sin(hb), math.cos(hb)
    de = va * (ca - cb) / omega + alpha * (-d * cb / omega + (sb - sa) / (omega * omega))
    dn = va * (sb - sa) / omega + alpha * (d * sb / omega + (cb - ca) / (omega * omega))
    return de, dn


@numba.njit(cache=True, nogil=True, inline="always")
def _travel_time(v0, alpha, t_acc, v1, cap):
    """When the travel from now reaches ``cap`` (inf if never): v0 t + alpha t^2 / 2 until
    ``t_acc``, then v1 t."""
    if not abs(cap) < np.inf:
        return np.inf
    if cap <= 0.0:
        return 0.0
    s_acc = v0 * t_acc + 0.5 * alpha * t_acc * t_acc
    if cap <= s_acc:
        if alpha == 0.0:
            return cap / v0 if v0 > 0.0 else np.inf
        disc = v0 * v0 + 2.0 * alpha * cap
        disc = disc if disc > 0.0 else 0.0
        return (math.sqrt(disc) - v0) / alpha if alpha > 0.0 else 2.0 * cap / (v0 + math.sqrt(disc))
    if v1 <= 0.0:
        return np.inf
    return t_acc + (cap - s_acc) / v1


@numba.njit(cache=True, nogil=True)
def _breakpoints(out, t_turn, n_turn, t_acc, n_acc, t_stop, horizon_s):
    """The sorted distinct times in (0, horizon] at which a segment ends: the chords' ends, the
    pieces' ends, the stop and the horizon. Returns how many (into ``out``)."""
    k = 0
    for i in range(1, n_turn + 1):
        out[k] = t_turn * i / n_turn
        k += 1
    for i in range(1, n_acc + 1):
        out[k] = t_acc * i / n_acc
        k += 1
    out[k] = t_stop
    k += 1
    out[k] = horizon_s
    k += 1
    # insertion sort of at most MAX_SEGMENTS + 1 values, then drop those past the horizon or repeated
    for i in range(1, k):
        x = out[i]
        j = i - 1
        while j >= 0 and out[j] > x:
            out[j + 1] = out[j]
            j -= 1
        out[j + 1] = x
    n = 0
    for i in range(k):
        x = out[i]
        if x > 0.0 and x <= horizon_s and (n == 0 or x > out[n - 1] * (1.0 + 1e-12)):
            out[n] = x
            n += 1
    return n


@numba.njit(cache=True, nogil=True)
def candidate_segments(e0, n0, head_deg, v0, headings_deg, speeds_mps, cap, turn_rate_deg_s, accel_mps2, horizon_s):
    """Every candidate's path over ``horizon_s`` as straight segments (at most MAX_SEGMENTS):
    start times ``t0`` [C, S], start positions ``pe``/``pn`` [C, S], velocities ``ve``/``vn``
    [C, S] and how many each has [C] (its last ends at the horizon)."""
    c_n = headings_deg.shape[0]
    s_max = MAX_SEGMENTS
    t0 = np.zeros((c_n, s_max))
    pe = np.zeros((c_n, s_max))
    pn = np.zeros((c_n, s_max))
    ve = np.zeros((c_n, s_max))
    vn = np.zeros((c_n, s_max))
    count = np.zeros(c_n, dtype=np.int64)
    ends = np.empty(s_max + 2)
    omega_max = math.radians(turn_rate_deg_s)
    chord = math.radians(TURN_CHORD_DEG)
    h0 = math.radians(head_deg)
    for c in range(c_n):
        delta = math.radians(_turn_deg(head_deg, headings_deg[c]))
        dv = speeds_mps[c] - v0
        turning = omega_max > 0.0 and delta != 0.0
        t_turn = abs(delta) / omega_max if turning else 0.0
        omega = math.copysign(omega_max, delta) if turning else 0.0
        n_turn = int(math.ceil(abs(delta) / chord - 1e-9)) if turning else 0
        accelerating = accel_mps2 > 0.0 and dv != 0.0
        t_acc = abs(dv) / accel_mps2 if accelerating else 0.0
        alpha = math.copysign(accel_mps2, dv) if accelerating else 0.0
        v1 = speeds_mps[c] if accelerating else v0
        n_acc = ACCEL_PIECES if accelerating else 0
        t_stop = _travel_time(v0, alpha, t_acc, v1, cap[c])
        t_stop = t_stop if t_stop < horizon_s else horizon_s
        n = _breakpoints(ends, t_turn, n_turn, t_acc, n_acc, t_stop, horizon_s)
        e, no, h, ta = e0, n0, h0, 0.0
        for s in range(n):
            tb = ends[s]
            d = tb - ta
            t0[c, s], pe[c, s], pn[c, s] = ta, e, no
            if ta < t_stop * (1.0 - 1e-12) and d > 0.0:
                mid = ta + 0.5 * d
                om = omega if mid < t_turn else 0.0
                va = v0 + alpha * ta if ta < t_acc else v1
                al = alpha if mid < t_acc else 0.0
                de, dn = _displacement(h, om, va, al, d)
                ve[c, s], vn[c, s] = de / d, dn / d
                e, no, h = e + de, no + dn, h + om * d
            ta = tb
        count[c] = n
    return t0, pe, pn, ve, vn, count


@numba.njit(cache=True, nogil=True, inline="always")
def _range_integral(u0, u1, q):
    """The integral over [u0, u1] of sqrt(u^2 + q^2): (u s + q^2 asinh(u / q)) / 2 at both ends,
    s = sqrt(u^2 + q^2), the two asinh as one log of (u1 + s1) / (u0 + s0), each of those taken as
    q^2 / (s - u) where u < 0 (no cancellation)."""
    s0 = math.sqrt(u0 * u0 + q * q)
    s1 = math.sqrt(u1 * u1 + q * q)
    plain = u1 * s1 - u0 * s0
    if not q > 0.0:
        return 0.5 * plain          # u |u|: s = |u|
    g0 = u0 + s0 if u0 >= 0.0 else q * q / (s0 - u0)
    g1 = u1 + s1 if u1 >= 0.0 else q * q / (s1 - u1)
    return 0.5 * (plain + q * q * math.log(g1 / g0))


@numba.njit(cache=True, nogil=True)
def _segment_approach(segments, targets, own_e, own_n, safe_distance_m, horizon_s):
    """(Private: called only from ``candidates_approach``, whose cached machine code carries it,
    so it is never compiled on its own once the cache is warm -- and ``warm()`` need not reach
    it; public, ``test_warm_compiles_every_kernel`` run on its own failed on every run after the
    first, when nothing else had compiled it.)
    Every candidate's closest approach to every target sailing straight on, exactly, from the
    ``segments`` (t0, pe, pn, ve, vn, count of ``candidate_segments``) and the ``targets`` (te,
    tn, cog_deg, sog, radius [N]): ``cpa`` [C, N] (to the hull's edge), ``tcpa`` [C, N], own minus
    target there ``rel_e``/``rel_n`` [C, N], the ``intrusion`` [C, N] (the horizon's mean of
    max(0, 1 - (range - radius) / m); zeros when ``safe_distance_m`` is 0) and the present
    range [N] (to the hull's edge). Now counts: a target already at her closest has tcpa 0. A
    NaN or an infinity in a target's numbers gives NaN for it."""
    t0, pe, pn, ve, vn, count = segments
    te, tn, cog_deg, sog, radius = targets
    c_n, n_n = t0.shape[0], te.shape[0]
    cpa = np.empty((c_n, n_n))
    tcpa = np.empty((c_n, n_n))
    rel_e = np.empty((c_n, n_n))
    rel_n = np.empty((c_n, n_n))
    intrusion = np.zeros((c_n, n_n))
    range_m = np.empty(n_n)
    m = safe_distance_m
    intrude = m > 0.0
    for n in range(n_n):
        cog = math.radians(cog_deg[n])
        tve, tvn = sog[n] * math.sin(cog), sog[n] * math.cos(cog)
        r_hull = radius[n]
        reach = m + r_hull
        reach_sq = reach * reach
        range_m[n] = math.hypot(own_e - te[n], own_n - tn[n]) - r_hull
        if not (abs(te[n]) < np.inf and abs(tn[n]) < np.inf and abs(tve) < np.inf and abs(tvn) < np.inf
                and r_hull == r_hull):
            for c in range(c_n):     # a target with a NaN (or an infinity) in its numbers: NaN for it
                cpa[c, n] = tcpa[c, n] = rel_e[c, n] = rel_n[c, n] = math.nan
                intrusion[c, n] = math.nan if intrude else 0.0
            continue
        for c in range(c_n):
            best_sq = np.inf
            best_t, best_e, best_n = math.nan, math.nan, math.nan
            inside = 0.0
            k_n = count[c]
            for s in range(k_n):
                ta = t0[c, s]
                tb = t0[c, s + 1] if s + 1 < k_n else horizon_s
                d = tb - ta
                rx = pe[c, s] - (te[n] + tve * ta)
                ry = pn[c, s] - (tn[n] + tvn * ta)
                wx, wy = ve[c, s] - tve, vn[c, s] - tvn
                a = wx * wx + wy * wy
                dot = rx * wx + ry * wy
                moving = a > _STILL_MPS * _STILL_MPS
                tau = 0.0
                if moving:
                    tau = -dot / a
                    tau = tau if tau > 0.0 else 0.0
                    tau = tau if tau < d else d
                ex, ey = rx + wx * tau, ry + wy * tau
                q_sq = ex * ex + ey * ey
                if q_sq < best_sq:     # at the segment's end its end time itself: never past the horizon
                    best_sq, best_t, best_e, best_n = q_sq, tb if tau >= d else ta + tau, ex, ey
                if not intrude or d <= 0.0 or not q_sq < reach_sq:
                    continue           # never inside m on this segment
                if not moving:
                    inside += d * (1.0 - (math.sqrt(q_sq) - r_hull) / m)
                    continue
                # the range is sqrt(a) * sqrt(u^2 + q^2), u = tau - tau_free, q its least / sqrt(a)
                tau_free = -dot / a
                q = abs(rx * wy - ry * wx) / a
                half = reach_sq / a - q * q
                if not half > 0.0:
                    continue
                half = math.sqrt(half)
                lo = tau_free - half
                hi = tau_free + half
                lo = lo if lo > 0.0 else 0.0
                hi = hi if hi < d else d
                if hi <= lo:
                    continue
                inside += (1.0 + r_hull / m) * (hi - lo) - math.sqrt(a) * _range_integral(lo - tau_free, hi - tau_free,
                                                                                          q) / m
            cpa[c, n] = math.hypot(best_e, best_n) - r_hull
            tcpa[c, n] = best_t
            rel_e[c, n], rel_n[c, n] = best_e, best_n
            if intrude:
                x = inside / horizon_s
                intrusion[c, n] = x if x > 0.0 else 0.0
    return cpa, tcpa, rel_e, rel_n, intrusion, range_m


@numba.njit(cache=True, nogil=True)
def chord_error_bound_m(v0, speeds_mps, turn_rate_deg_s, accel_mps2):
    """The most a candidate's chords can stray from her exact path ([C], metres): the turn's
    sagitta at the fastest speed of the manoeuvre plus the change of speed's a T^2 / 8."""
    c_n = speeds_mps.shape[0]
    out = np.zeros(c_n)
    omega = math.radians(turn_rate_deg_s)
    for c in range(c_n):
        v = v0 if v0 > speeds_mps[c] else speeds_mps[c]
        sag = v / omega * (1.0 - math.cos(0.5 * math.radians(TURN_CHORD_DEG))) if omega > 0.0 else 0.0
        dv = abs(speeds_mps[c] - v0)
        acc = dv * dv / accel_mps2 / (8.0 * ACCEL_PIECES * ACCEL_PIECES) if accel_mps2 > 0.0 else 0.0
        out[c] = sag + acc
    return out


@numba.njit(cache=True, nogil=True)
def candidates_approach(own, headings_deg, speeds_mps, cap, hull, horizon_s, targets, safe_distance_m):
    """``_segment_approach`` of the ``candidate_segments`` flown from ``own`` (e0, n0, head_deg,
    v0) with ``hull`` (turn_rate_deg_s, accel_mps2): one compiled call."""
    e0, n0, head_deg, v0 = own
    turn_rate_deg_s, accel_mps2 = hull
    segments = candidate_segments(e0, n0, head_deg, v0, headings_deg, speeds_mps, cap, turn_rate_deg_s, accel_mps2,
                                  horizon_s)
    return _segment_approach(segments, targets, e0, n0, safe_distance_m, horizon_s)
