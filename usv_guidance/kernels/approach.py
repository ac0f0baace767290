"""CPA/TCPA of straight courses, the encounter screens and the collision-risk cost: the geometry
the decision layer scores (the candidates' closest approaches are ``segments``')."""

from __future__ import annotations

import math

import numba
import numpy as np

from usv_guidance.kernels.constants import SURELY
from usv_guidance.kernels.numeric import _clip0, _maximum, _minimum, _pairwise_sum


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
