"""Closest approach of candidate tracks and straight-sailing targets, CPA/TCPA, the encounter
screens and the collision-risk cost: the geometry the decision layer scores."""

from __future__ import annotations

import math

import numba
import numpy as np

from usv_guidance.kernels.constants import SURELY
from usv_guidance.kernels.numeric import _clip0, _maximum, _minimum, _pairwise_sum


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


@numba.njit(cache=True, nogil=True, error_model="numpy")
def collision_cost(cpa, tcpa, range_m, w, intrusion, no_intrusion, horizon_s, m, margins, weights):
    margin, clear_factor = margins
    w_risk, w_near, w_under, w_collision, w_depth, w_intrusion = weights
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
def encounter_screen(targets, own, planned, course, m, horizon_s):
    te, tn, cog_deg, sog, radius = targets
    e0, n0, ove, ovn, t_stop_s, v_own = own
    pve, pvn, p_t_stop_s, v_planned = course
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
