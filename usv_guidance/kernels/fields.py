"""The paper's potential terms at one point, compiled: the one definition of Eq. (4) and
Eq. (12). The candidate ring's kernel (``cells``) inlines them, and ``usv_guidance.fields``
makes its array functions of them (``numba.vectorize``), so the planner's potential and the
one the tools and tests draw are the same arithmetic in the same order."""

from __future__ import annotations

import numba

from usv_guidance.kernels.constants import TINY_RHO as _TINY


@numba.njit(cache=True, nogil=True, inline="always")
def attraction(rho_goal, xi):
    """Eq. (4): U_att = 1/2 xi rho(q, q_goal)^2."""
    return (0.5 * xi) * (rho_goal * rho_goal)


@numba.njit(cache=True, nogil=True, inline="always")
def goal_weighted_repulsion(rho_obs, rho_goal, rho0, eta):
    """Eq. (12): U_vrep = 1/2 eta (1/rho_obs - 1/rho0)^2 rho_goal^2 within rho0, else 0
    (``rho_obs`` at least ``TINY_RHO``; NaN stays NaN and repels nothing, as np.maximum and
    np.where take it)."""
    rho = rho_obs if rho_obs != rho_obs or rho_obs > _TINY else _TINY
    if rho <= rho0:
        a = 1.0 / rho - 1.0 / rho0
        return (0.5 * eta) * (a * a) * (rho_goal * rho_goal)
    return 0.0
