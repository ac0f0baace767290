"""Potential-field terms of the paper, Eq. (4)-(12), as pure functions over arrays.

All distances here are in *cells* (metres / cell size), the unit in which the
paper's Table 2 parameters were tuned; the potentials are dimensionless.
Symbols: ``rho_goal`` = distance to the goal waypoint, ``rho_obs`` = distance to
the nearest obstacle, ``rho0`` = the obstacles' influence radius.

The paper writes the attraction gain as delta in Eq. (4) and as xi in Table 2;
they are the same constant (``xi``). The classic repulsion gain k of Eq. (6) and
the goal-weighted gain eta of Eq. (12) both take Table 2's eta by default.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numba
import numpy as np


@dataclass(frozen=True)
class FieldParams:
    """Table 2 of the paper (alpha and beta, the cost weights, live in ``cost``)."""

    xi: float = 15.2          # attraction gain (delta in Eq. 4)
    eta: float = 4.5          # repulsion gain (k in Eq. 6, eta in Eq. 12)
    rho0_cells: float = 2.0   # obstacle influence radius, in cells

    def __post_init__(self) -> None:
        if not (self.xi > 0 and self.eta >= 0 and self.rho0_cells > 0):
            raise ValueError("xi and rho0 must be positive and eta non-negative")


from usv_guidance.kernels import fields as _kfields  # noqa: E402
from usv_guidance.kernels.constants import TINY_RHO as _TINY  # noqa: E402


@functools.cache
def _ufunc(name: str, n_args: int):
    """The compiled kernel ``kernels.fields.<name>`` over arrays, as a ufunc made on first use
    (its Python source: under NUMBA_DISABLE_JIT the kernel is that function itself). Loading
    one costs about 0.1 s, which a process whose planner never draws these (the daemon's
    LSDA-APF uses the kernels) need not pay at import."""
    kernel = getattr(_kfields, name)
    return numba.vectorize([f"float64({', '.join(['float64'] * n_args)})"], cache=True)(
        getattr(kernel, "py_func", kernel))


def attractive_potential(rho_goal, xi):
    # Eq. (4): U_att = 1/2 * xi * rho(q, q_goal)^2 (kernels.fields.attraction)
    return _ufunc("attraction", 2)(rho_goal, xi)


def attractive_force(d_goal, xi):
    """``d_goal`` = q_goal - q (vector(s), last axis 2)."""
    # Eq. (5): F_att = -grad U_att = xi * (q_goal - q)
    return xi * np.asarray(d_goal, dtype=float)


def repulsive_potential(rho_obs, rho0, k):
    # Eq. (6): U_rep = 1/2 k (1/rho - 1/rho0)^2 inside rho0, else 0
    rho = np.maximum(np.asarray(rho_obs, dtype=float), _TINY)
    return np.where(rho <= rho0, 0.5 * k * np.square(1.0 / rho - 1.0 / rho0), 0.0)


def repulsive_force(d_from_obs, rho0, k):
    """``d_from_obs`` = q - q0, from the nearest obstacle point to the vessel (last axis 2)."""
    d = np.asarray(d_from_obs, dtype=float)
    rho = np.maximum(np.linalg.norm(d, axis=-1), _TINY)
    # Eq. (7): F_rep = k (1/rho - 1/rho0) (1/rho^2) grad rho, grad rho = d / rho
    mag = np.where(rho <= rho0, k * (1.0 / rho - 1.0 / rho0) / np.square(rho), 0.0)
    return (mag / rho)[..., None] * d


def classic_total_potential(u_rep_sum, u_att):
    # Eq. (8): U = U_rep + U_att
    return u_rep_sum + u_att


def classic_total_force(f_rep_sum, f_att):
    # Eq. (9): F = -grad U = F_rep + F_att
    return np.asarray(f_rep_sum) + np.asarray(f_att)


def goal_weighted_repulsive_potential(rho_obs, rho_goal, rho0, eta):
    # Eq. (12): U_vrep = 1/2 eta (1/rho_obs - 1/rho0)^2 rho_goal^2 inside rho0, else 0
    # (kernels.fields.goal_weighted_repulsion)
    return _ufunc("goal_weighted_repulsion", 4)(rho_obs, rho_goal, rho0, eta)


def virtual_potential(rho_prev_goal, xi, status):
    # Eq. (11): U_viratt = 1/2 xi rho(v_pre, v_goal)^2 while v_status is true, else 0
    return np.where(status, 0.5 * xi * np.square(rho_prev_goal), 0.0)


def lsda_total_potential(u_att, u_rep_sum, u_vir):
    # Eq. (10): U_vtotal = U_vatt + sum_i U_vrep_i + U_viratt
    return u_att + u_rep_sum + u_vir
