"""Scalar helpers of the kernels: NumPy's own rules for one value (np.minimum, np.mod, an
argmin, a stable argsort) where a decision depends on them, and its pairwise summation
(a mean of the intrusion is one; the last bit of a sum decides a tie between candidates)."""

from __future__ import annotations

import math

import numba
import numpy as np

from usv_guidance.kernels.constants import REVERSAL_TOL_DEG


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


_INT_SAFE = 9.2e18     # beyond it (and for NaN) NumPy's float-to-int cast gives the least int64 on x86


@numba.njit(cache=True, nogil=True)
def _cell_index(x, n):
    """np.minimum(np.maximum(np.floor(x).astype(int), 0), n - 1) for one value."""
    if not abs(x) < _INT_SAFE:
        return 0
    i = int(math.floor(x))
    return min(max(i, 0), n - 1)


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


@numba.njit(cache=True, nogil=True, inline="always")
def _clip0(x):
    """np.clip(x, 0.0, None), which is np.maximum(x, 0.0): a NaN, and -0.0, kept."""
    return x if x >= 0.0 or x != x else 0.0


@numba.njit(cache=True, nogil=True, inline="always")
def _maximum(a, b):
    """np.maximum for one pair of floats: a NaN of either wins, else the first of two equal."""
    if a != a or b != b:
        return math.nan
    return a if a >= b else b


@numba.njit(cache=True, nogil=True)
def _linspace01(n):
    """np.linspace(0.0, 1.0, n) for n >= 2: i * (1 / (n - 1)), the last exactly 1."""
    t = np.empty(n)
    step = 1.0 / (n - 1)
    for i in range(n):
        t[i] = i * step + 0.0
    t[n - 1] = 1.0
    return t


@numba.njit(cache=True, nogil=True, inline="always")
def _wrap180(x):
    """geometry.wrap_deg_180 of one value: np.mod(x + 180, 360) - 180."""
    return _mod(x + 180.0, 360.0) - 180.0


@numba.njit(cache=True, nogil=True, inline="always")
def _closeness(x, scale_m):
    """np.minimum(np.maximum(1 - x / scale_m, 0), 1) of one closest approach: 1 at zero, 0 from
    ``scale_m`` out (``behaviours.rule.closeness``)."""
    return _minimum(_maximum(1.0 - x / scale_m, 0.0), 1.0)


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
