"""Predicted tracks: a turn at the turn rate with a change of speed at the acceleration, the
candidates' tracks, the escape ranges, the way back's waits, distinct courses."""

from __future__ import annotations

import math

import numba
import numpy as np

from usv_guidance.kernels.segments import candidates_approach
from usv_guidance.kernels.constants import SURELY
from usv_guidance.kernels.numeric import _minimum, _mod, _sign, _turn_deg


@numba.njit(cache=True, nogil=True, inline="always")
def _turn_track(out, i, start, manoeuvre, hull, t_mid, dt, capped):
    """One vessel's track of ``turn_tracks`` into row ``i`` of ``out`` (east, north, under_way): from
    ``start`` (e0, n0, head_deg), the ``manoeuvre`` (delta_deg, v0, dv, cap) at the ``hull``'s
    (turn_rate_deg_s, accel_mps2)."""
    east, north, under_way = out
    e0, n0, head_deg = start
    delta_deg, v0, dv, cap = manoeuvre
    turn_rate_deg_s, accel_mps2 = hull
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
        _turn_track((east, north, under_way), i, (e0[i], n0[i], head_deg[i]), (delta_deg[i], v0[i], dv[i], cap[i]),
                    (turn_rate_deg_s, accel_mps2), t_mid, dt, capped)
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
        _turn_track((east, north, under_way), i, (e0, n0, head_deg), (delta, v0, speeds_mps[i] - v0, cap[i]),
                    (turn_rate_deg_s, accel_mps2), t_mid, dt, capped)
    return t, east, north


@numba.njit(cache=True, nogil=True)
def escape_ranges(own, alterations_deg, hull, horizon_s, targets):
    e0, n0, head_deg, v0 = own
    c_n = alterations_deg.shape[0]
    heads = np.empty(c_n)
    for i in range(c_n):
        heads[i] = head_deg + alterations_deg[i]
    return candidates_approach(own, heads, np.full(c_n, v0), np.full(c_n, np.inf), hull, horizon_s, targets, 0.0)[0]


@numba.njit(cache=True, nogil=True, error_model="numpy")
def way_back_waits(rows, met, tracks, traffic, waits, scalars, k_n):
    index, beam, no_port, ref_deg = met
    head_deg, speed_mps, pred_east, pred_north, tcpa_s = tracks
    te, tn, cog_deg, sog, radius, lying = traffic
    gx, gy, h, m, cruise, turn_rate_deg_s, accel_mps2, port_tol_deg, range_clear_m, cpa_clear_m = scalars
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
            _turn_track((east, north, under_way), 0, (ex, ey, head), (delta, v0, cruise - v0, dist),
                        (turn_rate_deg_s, accel_mps2), t_mid, dt, True)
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
