"""The planner's inner loops, each as a NumPy reference and a compiled twin (numba).

The decision layer scores every candidate manoeuvre against every target over a predicted
horizon: arrays of candidates x targets x samples (54 x 20 x 240 in a busy meeting). In
NumPy each is a handful of whole-array passes, each allocating an array that size; the
compiled twin makes one pass with no temporaries.

The two give **bit-identical** results, so a decision never depends on which one ran:
each twin does the same float64 operations in the same order (``math.hypot`` is the C
library's, as ``np.hypot`` is; a mean is NumPy's pairwise summation, reproduced in
``_pairwise_sum``; an argmin keeps the first least value). ``tests/test_kernels.py``
checks every pair on random inputs, and ``tests/test_compiled_identity.py`` checks that
whole passages choose the same moves both ways.

The compiled path is the default. ``use_reference()`` (a context manager) or the
environment variable ``USV_GUIDANCE_KERNELS=reference`` (read once, at import) select the
NumPy one. numba itself is imported at the first call, not with the package (it costs
a few tenths of a second; ``usv-guidance --help`` must not pay them), and each kernel is
compiled once and cached on disk; ``warm()`` does both ahead of a control loop.
"""

from __future__ import annotations

import os
from contextlib import contextmanager

import numpy as np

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


def _compiled():
    global _jit
    if _jit is None:
        from usv_guidance import kernels_jit

        _jit = kernels_jit
    return _jit


def warm() -> None:
    """Import numba and compile (or load from the cache) every kernel now, on tiny inputs."""
    if _reference:
        return
    z = np.zeros((2, 3))
    closest_approach(z, z, z, z, np.zeros(2), 50.0)
    closest_approach(z, z, z, z, np.zeros(2), 0.0)
    resume_gap(np.zeros((1, 2, 3)), np.zeros((1, 2, 3)), np.ones((1, 2, 3), bool), np.zeros((2, 1, 3)),
               np.zeros((2, 1, 3)), np.zeros(1))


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
            return k.closest_approach(east, north, pe, pn, np.asarray(radius, dtype=float), float(safe_distance_m))
        kmin, dmin, de, dn, _ = k.closest_approach(east, north, pe, pn, np.asarray(radius, dtype=float), 0.0)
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


def resume_gap(east, north, under_way, te, tn, radius):
    """[R, W, M] the least range (to the edge of each hull, ``radius`` [M]) between R x W own-ship
    tracks ``east``/``north`` [R, W, K] and M straight tracks ``te``/``tn`` [W, M, K] over the
    samples where ``under_way`` [R, W, K] holds; ``inf`` - radius where it never does."""
    if not _reference:
        return _compiled().resume_gap(east, north, under_way, te, tn, np.asarray(radius, dtype=float))
    apart = np.hypot(east[:, :, None, :] - te[None], north[:, :, None, :] - tn[None])
    return np.where(under_way[:, :, None, :], apart, np.inf).min(axis=-1) - radius
