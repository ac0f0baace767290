"""The compiled twins of ``usv_guidance.kernels`` (numba; imported by it at the first call).

Each loop does the float64 operations of its NumPy reference in the same order, so the
results are bit-identical (``usv_guidance.kernels`` says how; ``tests/test_kernels.py``
checks it).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from usv_guidance.fields import _TINY
from usv_guidance.geometry import REVERSAL_TOL_DEG
from usv_guidance.kernels import FAR_OVERESTIMATE_CELLS, SURELY

_PW_BLOCK = 128   # NumPy's pairwise-summation block (PW_BLOCKSIZE in its loops)


@numba.njit(cache=True, nogil=True)
def _pairwise_leaf(a, lo, n):
    """NumPy's pairwise sum of ``a[lo:lo + n]`` for n <= one block: plain below 8 values,
    else eight running sums folded in pairs, then the rest."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    end = n - n % 8
    while i < end:
        j = lo + i
        r0 += a[j]
        r1 += a[j + 1]
        r2 += a[j + 2]
        r3 += a[j + 3]
        r4 += a[j + 4]
        r5 += a[j + 5]
        r6 += a[j + 6]
        r7 += a[j + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@numba.njit(cache=True, nogil=True)
def _pairwise_sum(a, lo, n):
    """NumPy's pairwise summation of ``a[lo:lo + n]`` (its ``pairwise_sum``), step for step:
    a block (``_PW_BLOCK``) or less is a leaf; more is split at half (rounded down to a
    multiple of 8) and the two halves' sums added. The same tree, walked with a stack, not
    recursion (numba's on-disk cache cannot load a recursive function); the order in which
    the leaves are summed does not matter, since a + b == b + a exactly."""
    if n <= _PW_BLOCK:
        return _pairwise_leaf(a, lo, n)
    los = np.empty(64, dtype=np.int64)
    ns = np.empty(64, dtype=np.int64)
    vals = np.empty(64)
    done = np.zeros(64, dtype=np.bool_)
    los[0], ns[0], done[0] = lo, n, False
    top = 0          # frames 0..top; a frame marked done waits for its two children's sums
    nv = 0
    while top >= 0:
        if ns[top] <= _PW_BLOCK:
            vals[nv] = _pairwise_leaf(a, los[top], ns[top])
            nv += 1
            top -= 1
        elif done[top]:
            vals[nv - 2] = vals[nv - 2] + vals[nv - 1]
            nv -= 1
            top -= 1
        else:
            done[top] = True
            n2 = ns[top] // 2
            n2 -= n2 % 8
            f_lo, f_n = los[top], ns[top]
            los[top + 1], ns[top + 1], done[top + 1] = f_lo, n2, False
            los[top + 2], ns[top + 2], done[top + 2] = f_lo + n2, f_n - n2, False
            top += 2
    return vals[0]


# The squares (cheap) rule out most samples (``kernels.SURELY``), and hypot (about 20 ns in
# glibc, ten times a square) runs only where it can matter: near the least range, and within
# the safe distance where the intrusion is counted.


@numba.njit(cache=True, nogil=True)
def _closest_plain(east, north, pe, pn, c, n, k_n):
    """The least range's sample by hypot at every sample, NumPy's argmin exactly (the first
    NaN wins, else the first least): for tracks with a non-finite square."""
    best = np.inf
    kb = 0
    for k in range(k_n):
        d = math.hypot(east[c, k] - pe[n, k], north[c, k] - pn[n, k])
        if d != d:
            return k
        if d < best:
            best = d
            kb = k
    return kb


@numba.njit(cache=True, nogil=True)
def closest_approach(east, north, pe, pn, radius, safe_distance_m):
    c_n, k_n = east.shape
    n_n = pe.shape[0]
    kmin = np.zeros((c_n, n_n), dtype=np.int64)
    dmin = np.empty((c_n, n_n))
    de_at = np.empty((c_n, n_n))
    dn_at = np.empty((c_n, n_n))
    intrusion = np.zeros((c_n, n_n))
    fill = np.empty(k_n)
    sq = np.empty(k_n)
    intrude = safe_distance_m != 0.0
    for c in range(c_n):
        for n in range(n_n):
            q_min = np.inf
            finite = True
            for k in range(k_n):
                de = east[c, k] - pe[n, k]
                dn = north[c, k] - pn[n, k]
                q = de * de + dn * dn
                sq[k] = q
                if not q < np.inf:          # NaN or inf: hypot's own rules, sample by sample
                    finite = False
                elif q < q_min:
                    q_min = q
            if finite:
                bound = q_min * SURELY
                best = np.inf
                kb = 0
                for k in range(k_n):
                    if sq[k] <= bound:
                        d = math.hypot(east[c, k] - pe[n, k], north[c, k] - pn[n, k])
                        if d < best:
                            best = d
                            kb = k
            else:
                kb = _closest_plain(east, north, pe, pn, c, n, k_n)
            kmin[c, n] = kb
            de = east[c, kb] - pe[n, kb]
            dn = north[c, kb] - pn[n, kb]
            de_at[c, n] = de
            dn_at[c, n] = dn
            dmin[c, n] = math.hypot(de, dn)
            if not intrude:
                continue
            r = radius[n]
            reach = safe_distance_m + r     # beyond it a sample's intrusion is 0
            reach_sq = reach * reach * SURELY if reach >= 0.0 and finite else np.inf
            if finite and not q_min <= reach_sq:
                continue                    # every sample beyond reach: 0, as intrusion holds
            for k in range(k_n):
                if sq[k] <= reach_sq or not finite:
                    d = math.hypot(east[c, k] - pe[n, k], north[c, k] - pn[n, k])
                    x = 1.0 - (d - r) / safe_distance_m
                    fill[k] = x if x > 0.0 or x != x else 0.0
                else:
                    fill[k] = 0.0
            intrusion[c, n] = (0.0 + _pairwise_sum(fill, 0, k_n)) / k_n
    return kmin, dmin, de_at, dn_at, intrusion


@numba.njit(cache=True, nogil=True)
def target_approach(east, north, t, te, tn, cog_deg, sog, radius, own_e, own_n, safe_distance_m):
    n_n, k_n = te.shape[0], t.shape[0]
    pe = np.empty((n_n, k_n))
    pn = np.empty((n_n, k_n))
    for n in range(n_n):          # kinematics.straight_positions
        cog = math.radians(cog_deg[n])
        ve, vn = sog[n] * math.sin(cog), sog[n] * math.cos(cog)
        for k in range(k_n):
            pe[n, k] = te[n] + ve * t[k]
            pn[n, k] = tn[n] + vn * t[k]
    kmin, dmin, de_at, dn_at, intrusion = closest_approach(east, north, pe, pn, radius, safe_distance_m)
    c_n = east.shape[0]
    cpa = np.empty((c_n, n_n))
    tcpa = np.empty((c_n, n_n))
    rel_e = np.empty((c_n, n_n))
    rel_n = np.empty((c_n, n_n))
    range_m = np.empty(n_n)
    for n in range(n_n):
        de, dn = own_e - te[n], own_n - tn[n]
        now = math.hypot(de, dn)
        range_m[n] = now - radius[n]
        for c in range(c_n):
            if now <= dmin[c, n]:     # already at her closest
                cpa[c, n], tcpa[c, n], rel_e[c, n], rel_n[c, n] = now - radius[n], 0.0, de, dn
            else:
                cpa[c, n], tcpa[c, n] = dmin[c, n] - radius[n], t[kmin[c, n]]
                rel_e[c, n], rel_n[c, n] = de_at[c, n], dn_at[c, n]
    return cpa, tcpa, rel_e, rel_n, intrusion, range_m


_INT_SAFE = 9.2e18     # beyond it (and for NaN) NumPy's float-to-int cast gives the least int64 on x86


@numba.njit(cache=True, nogil=True)
def _cell_index(x, n):
    """np.minimum(np.maximum(np.floor(x).astype(int), 0), n - 1) for one value."""
    if not abs(x) < _INT_SAFE:
        return 0
    i = int(math.floor(x))
    return min(max(i, 0), n - 1)


@numba.njit(cache=True, nogil=True, inline="always")
def _obstacle_distance_one(x, y, nx, ny, pad, r):
    w, h = nx.shape
    pw, ph = pad.shape
    ix, iy = _cell_index(x, w), _cell_index(y, h)
    ox, oy = float(nx[ix, iy]), float(ny[ix, iy])
    ox = min(max(x, ox), ox + 1.0) if x == x else x
    oy = min(max(y, oy), oy + 1.0) if y == y else y
    far = math.hypot(x - ox, y - oy)
    if r <= 0 or not far < r + FAR_OVERESTIMATE_CELLS + 1e-9:
        return far
    bx, by = int(math.floor(x)), int(math.floor(y))
    best = np.inf
    for a in range(-r, r + 1):
        cx = bx + a
        px = min(max(cx + r, 0), pw - 1)
        dx = max(abs(x - (cx + 0.5)) - 0.5, 0.0)
        for b in range(-r, r + 1):
            cy = by + b
            if pad[px, min(max(cy + r, 0), ph - 1)]:
                dy = max(abs(y - (cy + 0.5)) - 0.5, 0.0)
                d2 = dx * dx + dy * dy
                if d2 < best:
                    best = d2
    return min(math.sqrt(best), far)


@numba.njit(cache=True, nogil=True)
def obstacle_distance(fx, fy, nx, ny, pad, r):
    out = np.empty(fx.shape[0])
    for p in range(fx.shape[0]):
        out[p] = _obstacle_distance_one(fx[p], fy[p], nx, ny, pad, r)
    return out


@numba.njit(cache=True, nogil=True, inline="always")
def _lsda_one(x, y, gx, gy, nx, ny, pad, r, rocks, xi, eta, rho0):
    """Eq. (10) without vessels or a virtual term at one point."""
    rg = math.hypot(x - gx, y - gy)
    ro = _obstacle_distance_one(x, y, nx, ny, pad, r) if rocks else np.inf
    u_att = (0.5 * xi) * (rg * rg)                                    # Eq. (4)
    rho = ro if ro != ro or ro > _TINY else _TINY
    if rho <= rho0:                                                   # Eq. (12)
        a = 1.0 / rho - 1.0 / rho0
        u_rep = (0.5 * eta) * (a * a) * (rg * rg)
    else:
        u_rep = 0.0
    return (u_att + u_rep) + 0.0                                      # Eq. (10), no virtual term


@numba.njit(cache=True, nogil=True)
def lsda_potential(fx, fy, gx, gy, nx, ny, pad, r, rocks, xi, eta, rho0):
    out = np.empty(fx.shape[0])
    for p in range(fx.shape[0]):
        out[p] = _lsda_one(fx[p], fy[p], gx, gy, nx, ny, pad, r, rocks, xi, eta, rho0)
    return out


@numba.njit(cache=True, nogil=True)
def pick_descent(free, u_end, u_now, headings_deg, own_heading_deg, mask):
    n = u_end.shape[0]
    best_dec = -np.inf
    any_ok = False
    for i in range(n):
        if free[i] and u_end[i] < u_now and mask[i]:
            any_ok = True
            d = u_now - u_end[i]
            if d > best_dec or d != d:
                best_dec = d
    if not any_ok:
        return -1
    bound = 0.9 * best_dec
    k = 0
    best_turn = np.inf
    nan = False
    for i in range(n):
        if free[i] and u_end[i] < u_now and mask[i] and u_now - u_end[i] >= bound:
            turn = abs((headings_deg[i] - own_heading_deg + 180.0) % 360.0 - 180.0)
        else:
            turn = np.inf
        if nan:
            continue
        if turn != turn:
            nan = True
            k = i
        elif turn < best_turn or i == 0:
            best_turn = turn
            k = i
    return k


@numba.njit(cache=True, nogil=True)
def _cell_blocks(occ, cx, cy, allow_off_grid):
    """A cell a segment touches blocks it: occupied, or off the grid unless that is allowed."""
    w, h = occ.shape
    if 0 <= cx < w and 0 <= cy < h:
        return occ[cx, cy]
    return not allow_off_grid


@numba.njit(cache=True, nogil=True, error_model="numpy")
def segments_free(occ, fx0, fy0, fx1, fy1, allow_off_grid, t):
    n = t.shape[0]
    out = np.empty(fx1.shape[0], dtype=np.bool_)
    for s in range(fx1.shape[0]):
        ddx, ddy = fx1[s] - fx0, fy1[s] - fy0
        blocked = False
        px = py = 0.0
        ax = ay = 0
        for j in range(n):
            qx = fx0 + ddx * t[j]
            qy = fy0 + ddy * t[j]
            bx = int(math.floor(qx)) if abs(qx) < _INT_SAFE else -(2 ** 62)
            by = int(math.floor(qy)) if abs(qy) < _INT_SAFE else -(2 ** 62)
            if _cell_blocks(occ, bx, by, allow_off_grid):
                blocked = True
                break
            if j > 0 and ax != bx and ay != by:   # a diagonal step: the side cell it crosses
                tx = (float(max(ax, bx)) - px) / (qx - px)
                ty = (float(max(ay, by)) - py) / (qy - py)
                # the vertical border first: cell (bx, ay); the horizontal first: (ax, by); a corner: both
                if ((tx <= ty + 1e-12 and _cell_blocks(occ, bx, ay, allow_off_grid))
                        or (ty <= tx + 1e-12 and _cell_blocks(occ, ax, by, allow_off_grid))):
                    blocked = True
                    break
            px, py, ax, ay = qx, qy, bx, by
        out[s] = not blocked
    return out


@numba.njit(cache=True, nogil=True)
def _sign(x):
    """np.sign for one float (NaN stays NaN, either zero gives +0)."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return x if x != x else 0.0


@numba.njit(cache=True, nogil=True)
def _minimum(a, b):
    """np.minimum for one pair of floats: a NaN of either wins, and of two equal values the
    second (NumPy's ``A < B ? A : B``, which tells -0.0 from 0.0)."""
    if a != a or b != b:
        return math.nan
    return a if a < b else b


@numba.njit(cache=True, nogil=True, inline="always")
def _turn_track(east, north, under_way, i, e0, n0, head_deg, delta_deg, v0, dv, cap, turn_rate_deg_s, accel_mps2,
                t_mid, dt, capped):
    """One vessel's track of ``turn_tracks`` into row ``i`` of ``east``/``north``/``under_way``."""
    k_n = t_mid.shape[0]
    sd, ad = _sign(delta_deg), abs(delta_deg)
    sv, av = _sign(dv), abs(dv)
    travel = ce = cn = 0.0
    last = math.nan
    sin_h = cos_h = 0.0
    for k in range(k_n):
        turned = sd * _minimum(turn_rate_deg_s * t_mid[k], ad)
        heading = math.radians(head_deg + turned)
        if heading != last:      # once the turn is done the heading repeats: so do its sine and cosine
            last = heading
            sin_h, cos_h = math.sin(heading), math.cos(heading)
        step = (v0 + sv * _minimum(accel_mps2 * t_mid[k], av)) * dt
        travel = step if k == 0 else travel + step       # np.cumsum: the first term as it is
        before = travel - step
        under_way[i, k] = before < cap
        if capped:     # np.clip(cap - before, 0, step): NaN of either wins, else max then min
            x = cap - before
            if x != x or step != step:
                step = math.nan
            else:
                x = x if x > 0.0 else 0.0
                step = x if x < step else step
        de = step * sin_h
        dn = step * cos_h
        ce = de if k == 0 else ce + de
        cn = dn if k == 0 else cn + dn
        east[i, k] = e0 + ce
        north[i, k] = n0 + cn


@numba.njit(cache=True, nogil=True)
def turn_tracks(e0, n0, head_deg, delta_deg, v0, dv, cap, turn_rate_deg_s, accel_mps2, t_mid, dt, capped):
    n_n = e0.shape[0]
    k_n = t_mid.shape[0]
    east = np.empty((n_n, k_n))
    north = np.empty((n_n, k_n))
    under_way = np.empty((n_n, k_n), dtype=np.bool_)
    for i in range(n_n):
        _turn_track(east, north, under_way, i, e0[i], n0[i], head_deg[i], delta_deg[i], v0[i], dv[i], cap[i],
                    turn_rate_deg_s, accel_mps2, t_mid, dt, capped)
    return east, north, under_way


@numba.njit(cache=True, nogil=True, inline="always")
def _sample_times(horizon_s, samples):
    """kernels._sample_times: the step, and the ends and middles of ``samples`` steps over ``horizon_s``."""
    dt = horizon_s / samples
    t = np.empty(samples)
    t_mid = np.empty(samples)
    for k in range(samples):
        t[k] = dt * (k + 1)
        t_mid[k] = t[k] - 0.5 * dt
    return dt, t, t_mid


@numba.njit(cache=True, nogil=True)
def candidate_tracks(e0, n0, head_deg, v0, headings_deg, speeds_mps, cap, turn_rate_deg_s, accel_mps2, horizon_s,
                     samples):
    c_n = headings_deg.shape[0]
    dt, t, t_mid = _sample_times(horizon_s, samples)
    capped = False
    for i in range(c_n):
        if abs(cap[i]) < np.inf:
            capped = True
    east = np.empty((c_n, samples))
    north = np.empty((c_n, samples))
    under_way = np.empty((c_n, samples), dtype=np.bool_)
    for i in range(c_n):
        delta = _turn_deg(head_deg, headings_deg[i])
        _turn_track(east, north, under_way, i, e0, n0, head_deg, delta, v0, speeds_mps[i] - v0, cap[i],
                    turn_rate_deg_s, accel_mps2, t_mid, dt, capped)
    return t, east, north


@numba.njit(cache=True, nogil=True)
def escape_ranges(e0, n0, head_deg, v0, alterations_deg, turn_rate_deg_s, accel_mps2, horizon_s, samples, te, tn,
                  cog_deg, sog, radius):
    c_n = alterations_deg.shape[0]
    heads = np.empty(c_n)
    for i in range(c_n):
        heads[i] = head_deg + alterations_deg[i]
    t, east, north = candidate_tracks(e0, n0, head_deg, v0, heads, np.full(c_n, v0), np.full(c_n, np.inf),
                                      turn_rate_deg_s, accel_mps2, horizon_s, samples)
    return target_approach(east, north, t, te, tn, cog_deg, sog, radius, e0, n0, 0.0)[0]


@numba.njit(cache=True, nogil=True, inline="always")
def _mod(a, b):
    """np.mod (NumPy's npy_divmod remainder) for one pair: fmod, moved to the divisor's sign;
    a zero remainder takes the divisor's sign."""
    mod = np.fmod(a, b)
    if b == 0.0:
        return mod
    if mod != 0.0:
        if (b < 0.0) != (mod < 0.0):
            mod += b
    else:
        mod = math.copysign(0.0, b)
    return mod


@numba.njit(cache=True, nogil=True, inline="always")
def _turn_deg(current_deg, commanded_deg):
    """geometry.turn_deg for one pair: the short way, wrapped as np.mod wraps, a reversal to starboard."""
    delta = _mod(commanded_deg - current_deg + 180.0, 360.0) - 180.0
    return 180.0 if delta <= -180.0 + REVERSAL_TOL_DEG else delta


@numba.njit(cache=True, nogil=True, error_model="numpy")
def way_back_waits(rows, index, head_deg, speed_mps, pred_east, pred_north, tcpa_s, gx, gy, te, tn, cog_deg, sog,
                   radius, lying, beam, no_port, ref_deg, waits, h, m, cruise, turn_rate_deg_s, accel_mps2, k_n,
                   port_tol_deg, range_clear_m, cpa_clear_m):
    r_n = rows.shape[0]
    w_n = waits.shape[0]
    m_n = index.shape[0]
    last = pred_east.shape[1] - 1
    dt, t, t_mid = _sample_times(h, k_n)
    # every vessel met, sailing straight on
    vx, vy = np.empty(m_n), np.empty(m_n)
    for j in range(m_n):
        cog = math.radians(cog_deg[index[j]])
        vx[j], vy[j] = sog[index[j]] * math.sin(cog), sog[index[j]] * math.cos(cog)
    out = np.zeros(r_n)
    east = np.empty((1, k_n))
    north = np.empty((1, k_n))
    under_way = np.empty((1, k_n), dtype=np.bool_)
    sq = np.empty(k_n)
    for r in range(r_n):
        c = rows[r]
        pe, pn = pred_east[c, last], pred_north[c, last]
        if not math.hypot(gx - pe, gy - pn) > 0.01 * m:
            continue            # she ends at the waypoint: nothing is left to do
        head, v0 = head_deg[c], speed_mps[c]
        rad0 = math.radians(head)
        ve0, vn0 = v0 * math.sin(rad0), v0 * math.cos(rad0)
        out[r] = waits[w_n - 1]
        for w in range(w_n):    # the first wait that clears every meeting (argmax of the reference)
            ex = pe + ve0 * waits[w] * h
            ey = pn + vn0 * waits[w] * h
            to_goal = math.degrees(math.atan2(gx - ex, gy - ey))
            delta = _turn_deg(head, to_goal)
            dist = math.hypot(gx - ex, gy - ey)
            _turn_track(east, north, under_way, 0, ex, ey, head, delta, v0, cruise - v0, dist,
                        turn_rate_deg_s, accel_mps2, t_mid, dt, True)
            later = h * (1.0 + waits[w])
            clear = True
            for j in range(m_n):
                i = index[j]
                qx = te[i] + vx[j] * later
                qy = tn[i] + vy[j] * later
                rx, ry = qx - ex, qy - ey
                if (no_port[j] and not lying[i]
                        and _mod(to_goal - ref_deg[j] + 180.0, 360.0) - 180.0 < -port_tol_deg):
                    wx, wy = vx[j] - ve0, vy[j] - vn0
                    den = wx * wx + wy * wy
                    if den == den and not den > 1e-12:    # np.maximum(den, 1e-12), a NaN kept
                        den = 1e-12
                    tcpa_end = -(rx * wx + ry * wy) / den
                    ended = ((tcpa_s[c, i] < h - 1e-9 or tcpa_end <= 0.0)
                             and math.hypot(rx, ry) - radius[i] > range_clear_m)
                    if ended and beam[j]:
                        rel = _mod(math.degrees(math.atan2(rx, ry)) - head, 360.0)
                        ended = rel > 90.0 and rel < 270.0
                    if not ended:
                        clear = False
                        break
                # the least range of the turn back to the other sailing straight on: the squares
                # first, hypot only near the least one (SURELY)
                q_min = np.inf
                finite = True
                for k in range(k_n):
                    if under_way[0, k]:
                        dx = east[0, k] - (qx + vx[j] * t[k])
                        dy = north[0, k] - (qy + vy[j] * t[k])
                        q = dx * dx + dy * dy
                        sq[k] = q
                        if not q < np.inf:
                            finite = False
                            break
                        if q < q_min:
                            q_min = q
                bound = q_min * SURELY if finite else np.inf
                best = np.inf
                for k in range(k_n):
                    if under_way[0, k] and (not finite or sq[k] <= bound):
                        d = math.hypot(east[0, k] - (qx + vx[j] * t[k]), north[0, k] - (qy + vy[j] * t[k]))
                        if d < best or d != d:   # np.min keeps a NaN
                            best = d
                            if d != d:
                                break
                if not best - radius[i] >= cpa_clear_m:
                    clear = False
                    break
            if clear:
                out[r] = waits[w]
                break
    return out


@numba.njit(cache=True, nogil=True, inline="always")
def _clip0(x):
    """np.clip(x, 0.0, None), which is np.maximum(x, 0.0): a NaN, and -0.0, kept."""
    return x if x >= 0.0 or x != x else 0.0


@numba.njit(cache=True, nogil=True, error_model="numpy")
def collision_cost(cpa, tcpa, range_m, w, intrusion, no_intrusion, horizon_s, m, margin, clear_factor, w_risk, w_near,
                   w_under, w_collision, w_depth, w_intrusion):
    c_n, n_n = cpa.shape
    out = np.empty(c_n)
    row = np.empty(n_n)
    risk_m = margin * m
    band_m = (clear_factor - 1.0) * m
    clear_m = clear_factor * m
    third_m = m / 3.0
    for c in range(c_n):
        for n in range(n_n):
            x = cpa[c, n]
            t = tcpa[c, n]
            t = t if t >= 0.0 or t != t else 0.0                      # np.maximum(t, 0.0): a NaN, and -0.0, kept
            urgency = 1.0 if range_m[n] < m else 1.0 / (1.0 + t / horizon_s)
            shortfall = _clip0(1.0 - x / risk_m)
            depth = _clip0(1.0 - x / m)
            near = (clear_m - x) / band_m                              # np.clip(.., 0.0, 1.0): max, then min
            if near == near:
                near = near if near > 0.0 else 0.0
                near = near if near < 1.0 else 1.0
            inside = 0.0 if no_intrusion else intrusion[c, n]
            under = 1.0 if x < m else 0.0
            hit = 1.0 if x < third_m else 0.0
            row[n] = w[c, n] * (urgency * (w_risk * (shortfall * shortfall) + w_near * near + w_under * under
                                           + w_collision * hit) + w_depth * depth + w_intrusion * inside)
        out[c] = 0.0 + _pairwise_sum(row, 0, n_n)
    return out


@numba.njit(cache=True, nogil=True)
def _cpa_tcpa(rx, ry, vx, vy, horizon_s):
    """colregs.cpa_tcpa's array arithmetic for one target (np.clip's max then min)."""
    v2 = vx * vx + vy * vy
    t = -(rx * vx + ry * vy) / v2 if v2 > 1e-12 else 0.0
    if t != t:
        tc = t
    else:
        tc = t if t > 0.0 else 0.0
        tc = tc if tc < horizon_s else horizon_s
    return math.hypot(rx + vx * tc, ry + vy * tc), t


@numba.njit(cache=True, nogil=True, error_model="numpy")
def target_geometry(te, tn, cog_deg, sog, radius, e0, n0, ove, ovn, t_stop_s):
    n_n = te.shape[0]
    rng_out = np.empty(n_n)
    cpa_out = np.empty(n_n)
    tcpa_out = np.empty(n_n)
    closing = np.empty(n_n)
    stops = abs(t_stop_s) < np.inf
    for i in range(n_n):
        cog = math.radians(cog_deg[i])
        rx, ry = te[i] - e0, tn[i] - n0
        tvx, tvy = sog[i] * math.sin(cog), sog[i] * math.cos(cog)
        vx, vy = tvx - ove, tvy - ovn
        rng = math.hypot(rx, ry)
        cpa, tcpa = _cpa_tcpa(rx, ry, vx, vy, t_stop_s)
        if stops:
            cpa2, t2 = _cpa_tcpa(rx + vx * t_stop_s, ry + vy * t_stop_s, tvx, tvy, np.inf)
            if cpa2 < cpa and t2 > 0:
                cpa, tcpa = cpa2, t_stop_s + t2
            else:
                tcpa = _minimum(tcpa, t_stop_s)
        closing[i] = -(rx * vx + ry * vy) / rng if rng > 0 else 0.0
        rng_out[i] = rng - radius[i]
        cpa_out[i] = cpa - radius[i]
        tcpa_out[i] = tcpa
    return rng_out, cpa_out, tcpa_out, closing


@numba.njit(cache=True, nogil=True, inline="always")
def _maximum(a, b):
    """np.maximum for one pair of floats: a NaN of either wins, else the first of two equal."""
    if a != a or b != b:
        return math.nan
    return a if a >= b else b


@numba.njit(cache=True, nogil=True, error_model="numpy")
def maybe_within(te, tn, e0, n0, reach):
    n_n = te.shape[0]
    one = reach.shape[0] == 1
    out = np.empty(n_n, dtype=np.int64)
    k = 0
    for i in range(n_n):
        de, dn = te[i] - e0, tn[i] - n0
        r = reach[0] if one else reach[i]
        if de * de + dn * dn <= r * r * SURELY:
            out[k] = i
            k += 1
    return out[:k]


@numba.njit(cache=True, nogil=True, error_model="numpy")
def trigger_screen(te, tn, sog, e0, n0, v0, m, horizon_s):
    n_n = te.shape[0]
    near = np.empty(n_n, dtype=np.bool_)
    for i in range(n_n):
        near[i] = math.hypot(te[i] - e0, tn[i] - n0) < m + _maximum(v0, v0 + sog[i]) * horizon_s
    return near


@numba.njit(cache=True, nogil=True, error_model="numpy")
def encounter_screen(te, tn, cog_deg, sog, radius, e0, n0, ove, ovn, t_stop_s, v_own, planned, pve, pvn, p_t_stop_s,
                     v_planned, m, horizon_s):
    rng, cpa, tcpa, closing = target_geometry(te, tn, cog_deg, sog, radius, e0, n0, ove, ovn, t_stop_s)
    n_n = te.shape[0]
    look = np.empty(n_n, dtype=np.bool_)
    use = np.zeros(n_n, dtype=np.bool_)
    for i in range(n_n):
        look[i] = cpa[i] < m and tcpa[i] > 0 and rng[i] < m + _maximum(v_own, closing[i]) * horizon_s
    if planned:
        p_rng, p_cpa, p_tcpa, p_closing = target_geometry(te, tn, cog_deg, sog, radius, e0, n0, pve, pvn, p_t_stop_s)
        for i in range(n_n):
            ahead = (p_cpa[i] < m and p_tcpa[i] > 0
                     and p_rng[i] < m + _maximum(v_planned, p_closing[i]) * horizon_s)
            if ahead and not look[i]:
                use[i] = True
                cpa[i], tcpa[i], closing[i] = p_cpa[i], p_tcpa[i], p_closing[i]
            look[i] = look[i] or ahead
    return rng, cpa, tcpa, closing, look, use


@numba.njit(cache=True, nogil=True, error_model="numpy")
def headings_cpa(headings_deg, speed_mps, own_e, own_n, te, tn, cog_deg, sog, radius):
    h_n, n_n = headings_deg.shape[0], te.shape[0]
    out = np.full(h_n, np.inf)
    for j in range(h_n):
        rad = math.radians(headings_deg[j])
        ove, ovn = speed_mps * math.sin(rad), speed_mps * math.cos(rad)
        for n in range(n_n):
            cog = math.radians(cog_deg[n])
            vx = sog[n] * math.sin(cog) - ove
            vy = sog[n] * math.cos(cog) - ovn
            d = _cpa_tcpa(te[n] - own_e, tn[n] - own_n, vx, vy, np.inf)[0] - radius[n]
            if n == 0 or d < out[j] or d != d:     # np.min over the targets: a NaN wins
                out[j] = d
                if d != d:
                    break
    return out


@numba.njit(cache=True, nogil=True)
def first_off_water(occ, east, north, kk, origin_e, origin_n, cell_m):
    c_n = east.shape[0]
    w, h = occ.shape
    out = np.full(c_n, -1, dtype=np.int64)
    for c in range(c_n):
        for k in range(kk):
            fx = (east[c, k] - origin_e) / cell_m
            fy = (north[c, k] - origin_n) / cell_m
            if not (fx >= 0 and fx < w and fy >= 0 and fy < h) or occ[int(math.floor(fx)), int(math.floor(fy))]:
                out[c] = k
                break
    return out


@numba.njit(cache=True, nogil=True)
def on_rocks(occ, east, north, origin_e, origin_n, cell_m):
    w, h = occ.shape
    out = np.zeros(east.shape[0], dtype=np.bool_)
    for p in range(east.shape[0]):
        fx = (east[p] - origin_e) / cell_m
        fy = (north[p] - origin_n) / cell_m
        if fx >= 0 and fx < w and fy >= 0 and fy < h:
            out[p] = occ[int(math.floor(fx)), int(math.floor(fy))]
    return out


@numba.njit(cache=True, nogil=True)
def distinct_courses(raw_deg):
    out = np.empty(raw_deg.shape[0])
    n = 0
    for i in range(raw_deg.shape[0]):
        h = raw_deg[i] % 360.0
        keep = True
        for j in range(n):
            if abs((h - out[j] + 180.0) % 360.0 - 180.0) <= 0.5:
                keep = False
                break
        if keep:
            out[n] = h
            n += 1
    return out[:n].copy()


@numba.njit(cache=True, nogil=True, error_model="numpy")
def pairs_closest_approach(b_east, b_north, a_east, a_north, pi, pj, dt_s):
    n = pi.shape[0]
    sep = np.empty(n)
    tc_out = np.empty(n)
    pax, pay = np.empty(n), np.empty(n)
    pbx, pby = np.empty(n), np.empty(n)
    for p in range(n):
        i, j = pi[p], pj[p]
        a0x, a0y, a1x, a1y = b_east[i], b_north[i], a_east[i], a_north[i]
        b0x, b0y, b1x, b1y = b_east[j], b_north[j], a_east[j], a_north[j]
        rx, ry = b0x - a0x, b0y - a0y
        vx = ((b1x - b0x) - (a1x - a0x)) / dt_s
        vy = ((b1y - b0y) - (a1y - a0y)) / dt_s
        d, t = _cpa_tcpa(rx, ry, vx, vy, dt_s)
        # np.minimum(np.maximum(t, 0), dt): NaN wins, ties give the second
        if t != t:
            f = t
        else:
            f = t if t > 0.0 else 0.0
            f = f if f < dt_s else dt_s
        f = f / dt_s
        sep[p] = d
        tc_out[p] = f * dt_s
        pax[p], pay[p] = a0x + (a1x - a0x) * f, a0y + (a1y - a0y) * f
        pbx[p], pby[p] = b0x + (b1x - b0x) * f, b0y + (b1y - b0y) * f
    return sep, tc_out, pax, pay, pbx, pby


@numba.njit(cache=True, nogil=True)
def _linspace01(n):
    """np.linspace(0.0, 1.0, n) for n >= 2: i * (1 / (n - 1)), the last exactly 1."""
    t = np.empty(n)
    step = 1.0 / (n - 1)
    for i in range(n):
        t[i] = i * step + 0.0
    t[n - 1] = 1.0
    return t


@numba.njit(cache=True, nogil=True, error_model="numpy")
def candidate_ring(px, py, gx, gy, heading_deg, goal_bearing_deg, base_headings, base_sin, base_cos, radius, occ,
                   nx, ny, pad, r, potential, xi, eta, rho0):
    n = base_headings.shape[0]
    m = n + 2
    headings = np.empty(m)
    fx = np.empty(m)
    fy = np.empty(m)
    for i in range(n):
        headings[i] = base_headings[i]
        fx[i] = px + radius * base_sin[i]
        fy[i] = py + radius * base_cos[i]
    headings[n] = heading_deg
    headings[n + 1] = goal_bearing_deg
    for k in range(n, m):
        rad = math.radians(headings[k])
        fx[k] = px + radius * math.sin(rad)
        fy[k] = py + radius * math.cos(rad)
    if math.hypot(gx - px, gy - py) <= radius:   # the goal itself is a candidate
        fx[m - 1] = gx
        fy[m - 1] = gy
    rocks = nx.size > 0
    d = _obstacle_distance_one(px, py, nx, ny, pad, r) if rocks else np.inf
    rf = float(r)
    clearance = max(rf, d - FAR_OVERESTIMATE_CELLS) if d > rf else d
    w, h = occ.shape
    free = np.empty(m, dtype=np.bool_)
    if clearance > radius and radius <= px < w - radius and radius <= py < h - radius:
        free[:] = True       # open water: every candidate segment is free
    else:
        longest = 0.0
        for i in range(m):
            d_i = math.hypot(fx[i] - px, fy[i] - py)
            if d_i > longest or d_i != d_i:
                longest = d_i
        free = segments_free(occ, px, py, fx, fy, False, _linspace01(max(2, int(math.ceil(longest / 0.5)) + 1)))
    u = np.empty(m + 1 if potential else 0)
    if potential:
        near = rocks and not clearance > radius + rho0   # beyond every rock's influence: no query
        for i in range(m):
            u[i] = _lsda_one(fx[i], fy[i], gx, gy, nx, ny, pad, r, near, xi, eta, rho0)
        u[m] = _lsda_one(px, py, gx, gy, nx, ny, pad, r, near, xi, eta, rho0)
    return headings, fx, fy, free, clearance, u


@numba.njit(cache=True, nogil=True, inline="always")
def _wrap180(x):
    """geometry.wrap_deg_180 of an array element: np.mod(x + 180, 360) - 180."""
    return _mod(x + 180.0, 360.0) - 180.0


@numba.njit(cache=True, nogil=True, inline="always")
def _closeness(x, scale_m):
    """Situation.closeness of one closest approach: np.minimum(np.maximum(1 - x / scale_m, 0), 1)."""
    return _minimum(_maximum(1.0 - x / scale_m, 0.0), 1.0)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def arbiter_terms(head, factor, speed, cpa, tcpa, range_m, intrusion, t_ground, pred_e, pred_n, rel_e, rel_n, cog_deg,
                  te, tn, sog, radius, lying, enc_i, enc_f, rule_i, rule_weight, meet_i, waits, scalars, wts):
    (horizon_s, m, nominal_deg, has_prev, prev_course, prev_factor, use_end, gx, gy, d0, cruise, turn_rate_deg_s,
     accel_mps2, resume_samples, range_clear_m, cpa_clear_m, first_n, runners_up, no_intrusion) = (
        scalars[0], scalars[1], scalars[2], scalars[3] != 0.0, scalars[4], scalars[5], scalars[6] != 0.0, scalars[7],
        scalars[8], scalars[9], scalars[10], scalars[11], scalars[12], int(scalars[13]), scalars[14], scalars[15],
        int(scalars[16]), int(scalars[17]), scalars[18] != 0.0)
    enc_index, enc_weight = enc_i[0], enc_i[1]
    enc_ref_deg, enc_ref_speed = enc_f[0], enc_f[1]
    rule_enc, rule_form, rule_latch = rule_i[0], rule_i[1], rule_i[2]
    k_end = pred_e.shape[1] - 1
    c_n = head.shape[0]
    n_n = cpa.shape[1]
    e_n = enc_index.shape[0]
    r_n = rule_enc.shape[0]
    (margin, clear_factor, w_risk, w_near, w_under, w_collision, w_depth, w_intrusion, w_ground, w_change, w_small8,
     apparent8_deg, w_course, w_speed, port_tol_deg, keep_course_deg, w_small, min_alteration_deg, w_ahead,
     w_starboard, w_keep) = (wts[0], wts[1], wts[2], wts[3], wts[4], wts[5], wts[6], wts[7], wts[8], wts[9], wts[10],
                            wts[11], wts[12], wts[13], wts[14], wts[15], wts[16], wts[17], wts[18], wts[19], wts[20])
    terms = np.zeros((5 + r_n, c_n))
    present = np.zeros(r_n, dtype=np.bool_)
    # the course each encounter held when it began, as each candidate alters from it
    alt = np.empty((e_n, c_n))
    keeps = np.empty((e_n, c_n), dtype=np.bool_)
    for e in range(e_n):
        ref = enc_ref_deg[e]
        v_ref = enc_ref_speed[e]
        tol = 0.05 * (0.1 if 0.1 > v_ref else v_ref)   # Python's max(v_ref, 0.1): the first unless the second is larger
        for c in range(c_n):
            a = _wrap180(head[c] - ref)
            alt[e, c] = a
            keeps[e, c] = abs(a) <= keep_course_deg and abs(speed[c] - v_ref) <= tol
    # collision risk (safety.risk_weights, then kernels.collision_cost)
    if n_n:
        w = np.ones((c_n, n_n))
        for e in range(e_n):
            i = enc_index[e]
            if enc_weight[e] == 1:        # bound to keep: not charged for keeping
                for c in range(c_n):
                    if keeps[e, c]:
                        w[c, i] = 0.0
            elif enc_weight[e] == 2:      # Rule 17(b): she alone must avoid
                for c in range(c_n):
                    w[c, i] = 2.0
        terms[0, :] = collision_cost(cpa, tcpa, range_m, w, intrusion, no_intrusion, horizon_s, m, margin,
                                     clear_factor, w_risk, w_near, w_under, w_collision, w_depth, w_intrusion)
    off_nominal = np.empty(c_n)   # Situation.off_nominal_deg: grounding, the waypoint and the reference ask
    for c in range(c_n):
        off = abs(_wrap180(head[c] - nominal_deg))
        off_nominal[c] = off
        # grounding (safety.grounding): the global behaviour's own course is exempt
        t = t_ground[c]
        if abs(t) < np.inf and not (off < 0.5 and factor[c] >= 1.0):
            terms[1, c] = w_ground * (2.0 - _minimum(t, horizon_s) / horizon_s)
        # rule 8 (steadiness.change_of_decision)
        if has_prev:
            turn = abs(_wrap180(head[c] - prev_course))
            small = 1.0 if turn > 1.0 and turn < apparent8_deg and factor[c] >= prev_factor else 0.0
            terms[2, c] = w_change * (turn / 90.0 + abs(factor[c] - prev_factor)) + w_small8 * small
        # waypoint (waypoint.deviation)
        if use_end:
            sp = math.hypot(gx - pred_e[c, k_end], gy - pred_n[c, k_end]) / d0
        else:
            sp = 1.0 - factor[c]
        terms[3, c] = w_course * (off / 90.0) + w_speed * sp
    # the rules, one row per open encounter that has one (give_way, head_on, overtaking, stand_on)
    scale_m = 3.0 * m
    for r in range(r_n):
        e = rule_enc[r]
        i = enc_index[e]
        form = rule_form[r]
        latch = rule_latch[r] != 0
        if latch:   # past the closest approach: only on the candidates that close the range again
            for c in range(c_n):
                if tcpa[c, i] > 0:
                    present[r] = True
            if not present[r]:
                continue
        present[r] = True
        rad_t = math.radians(cog_deg[i]) if n_n else 0.0
        sin_t, cos_t = math.sin(rad_t), math.cos(rad_t)
        for c in range(c_n):
            a = alt[e, c]
            port = rule_weight[r] * (1.0 if a < -port_tol_deg else 0.0)
            if form == 5:          # stand-on, bound to keep her course and speed
                v = w_keep * (0.0 if keeps[e, c] else 1.0)
            elif form == 6:        # stand-on with nothing to keep
                v = 0.0
            elif form == 7:        # stand-on acting for a vessel on her port side: no port turn
                v = port
            else:
                app = w_small * (1.0 if a > 1.0 and a < min_alteration_deg and factor[c] >= 1.0 else 0.0)
                clos = _closeness(cpa[c, i], scale_m)
                ahead = 0.0
                if form == 1 or form == 4:
                    along = rel_e[c, i] * sin_t + rel_n[c, i] * cos_t
                    ahead = 1.0 if along > 0 else 0.0
                if form == 1:      # crossing, give way: not to port, not ahead of her bow
                    v = (port + (w_ahead * ahead) * clos) + app
                elif form == 2:    # head-on: not to port, pass her port to port
                    rad = math.radians(head[c])
                    ex, ny = -rel_e[c, i], -rel_n[c, i]
                    starboard = 1.0 if (ex * math.cos(rad) - ny * math.sin(rad)) > 0 else 0.0
                    v = (port + app) + (w_starboard * starboard) * clos
                elif form == 3:    # overtaking, still abaft her beam
                    v = (port + app) * clos
                else:              # overtaking, forward of her beam: astern of her no side to keep
                    v = ((port + app) * clos) * ahead
            if latch:
                v = v * (1.0 if tcpa[c, i] > 0 else 0.0)
            terms[4 + r, c] = 0.0 + v
    so_far = np.zeros(c_n)
    for c in range(c_n):
        s = 0.0
        for k in range(4):
            s += terms[k, c]
        for r in range(r_n):
            if present[r]:
                s += terms[4 + r, c]
        so_far[c] = s
    # the way back (way_back.waiting), worked out first for the ``first_n`` cheapest candidates, then
    # for the others still no dearer than the best of those (arbiter.terms_of)
    back = terms[4 + r_n]
    m_n = meet_i.shape[1]
    if m_n:
        order = _stable_argsort(so_far)
        n_first = min(first_n, c_n)
        _way_back(order[:n_first], back, meet_i, enc_index, enc_f[0], enc_weight, keeps, head, speed, pred_e, pred_n,
                  tcpa, gx, gy, te, tn, cog_deg, sog, radius, lying, waits, horizon_s, m, cruise, turn_rate_deg_s,
                  accel_mps2, resume_samples, port_tol_deg, range_clear_m, cpa_clear_m, w_speed)
        bound = np.inf
        for q in range(n_first):
            c = order[q]
            v = so_far[c] + back[c]
            if v != v or bound != bound:
                bound = np.nan
            elif v < bound:
                bound = v
        rest = np.empty(c_n - n_first, dtype=np.int64)
        k = 0
        for q in range(n_first, c_n):
            if so_far[order[q]] <= bound:
                rest[k] = order[q]
                k += 1
        if k:
            _way_back(rest[:k], back, meet_i, enc_index, enc_f[0], enc_weight, keeps, head, speed, pred_e, pred_n,
                      tcpa, gx, gy, te, tn, cog_deg, sog, radius, lying, waits, horizon_s, m, cruise,
                      turn_rate_deg_s, accel_mps2, resume_samples, port_tol_deg, range_clear_m, cpa_clear_m, w_speed)
    total = np.empty(c_n)
    for c in range(c_n):
        total[c] = so_far[c] + back[c]
    # arbiter.decide's picks: the cheapest, the reference (the waypoint's course at cruise
    # speed), the target nearest to the cheapest, and the runners-up
    best = _argmin(total)
    nominal = np.empty(c_n)
    for c in range(c_n):
        nominal[c] = off_nominal[c] + 1000.0 * (1.0 - factor[c])
    picks = np.full(4 + runners_up, -1, dtype=np.int64)
    picks[0] = best
    picks[1] = _argmin(nominal)
    if n_n:
        picks[2] = _argmin(cpa[best])
    order = _stable_argsort(total)
    k = 0
    for q in range(1, min(1 + runners_up, c_n)):
        c = order[q]
        if c == best:
            continue
        picks[4 + k] = c
        k += 1
    picks[3] = k
    return terms, present, total, picks


@numba.njit(cache=True, nogil=True)
def _argmin(a):
    """np.argmin: the first least value, or the first NaN."""
    best = 0
    for i in range(a.shape[0]):
        if a[i] != a[i]:
            return i
        if a[i] < a[best]:
            best = i
    return best


@numba.njit(cache=True, nogil=True)
def _stable_argsort(a):
    """np.argsort(a, kind="stable"): ties in index order, NaNs last (an insertion sort: a few
    dozen candidates)."""
    n = a.shape[0]
    order = np.arange(n)
    for q in range(1, n):
        j = order[q]
        x = a[j]
        p = q - 1
        while p >= 0:
            y = a[order[p]]
            if x < y or (y != y and x == x):   # x sorts before y
                order[p + 1] = order[p]
                p -= 1
            else:
                break
        order[p + 1] = j
    return order


@numba.njit(cache=True, nogil=True)
def _way_back(rows, back, meet_i, enc_index, enc_ref, enc_weight, keeps, head, speed, pred_e, pred_n, tcpa, gx, gy, te,
              tn, cog_deg, sog, radius, lying, waits, horizon_s, m, cruise, turn_rate_deg_s, accel_mps2,
              resume_samples, port_tol_deg, range_clear_m, cpa_clear_m, w_speed):
    """way_back.waiting for the candidates ``rows``, added onto ``back``: W_SPEED x the wait, none
    for a candidate that keeps the course and speed of a stand-on vessel bound to keep them."""
    m_n = meet_i.shape[1]
    index = np.empty(m_n, dtype=np.int64)
    ref = np.empty(m_n)
    beam = np.empty(m_n, dtype=np.bool_)
    no_port = np.empty(m_n, dtype=np.bool_)
    for j in range(m_n):
        e = meet_i[0, j]
        index[j] = enc_index[e]
        ref[j] = enc_ref[e]
        beam[j] = meet_i[1, j] != 0
        no_port[j] = meet_i[2, j] != 0
    waited = way_back_waits(rows, index, head, speed, pred_e, pred_n, tcpa, gx, gy, te, tn, cog_deg, sog, radius, lying,
                            beam, no_port, ref, waits, horizon_s, m, cruise, turn_rate_deg_s, accel_mps2,
                            resume_samples, port_tol_deg, range_clear_m, cpa_clear_m)
    for q in range(rows.shape[0]):
        c = rows[q]
        cost = w_speed * waited[q]
        for j in range(m_n):
            e = meet_i[0, j]
            if enc_weight[e] == 1 and keeps[e, c]:
                cost = 0.0
        back[c] = back[c] + cost
