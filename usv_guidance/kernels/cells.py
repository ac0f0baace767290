"""The chart's cells: distance to the nearest rock, Eq. (10) without vessels, the candidate ring,
the steepest descent, straight segments through the cells, tracks that leave the water."""

from __future__ import annotations

import math

import numba
import numpy as np

from usv_guidance.kernels.constants import FAR_OVERESTIMATE_CELLS
from usv_guidance.kernels.fields import attraction, goal_weighted_repulsion
from usv_guidance.kernels.numeric import _INT_SAFE, _cell_index, _linspace01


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
    u_att = attraction(rg, xi)                                        # Eq. (4)
    u_rep = goal_weighted_repulsion(ro, rg, rho0, eta)                # Eq. (12)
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


@numba.njit(cache=True, nogil=True, error_model="numpy")
def candidate_ring(at, goal, heading_deg, goal_bearing_deg, base, radius, chart, r, potential, field):
    px, py = at
    gx, gy = goal
    base_headings, base_sin, base_cos = base
    occ, nx, ny, pad = chart
    xi, eta, rho0 = field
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
