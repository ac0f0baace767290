import numpy as np
import pytest

from usv_guidance.fields import (
    FieldParams,
    attractive_force,
    attractive_potential,
    goal_weighted_repulsive_potential,
    lsda_total_potential,
    repulsive_force,
    repulsive_potential,
    virtual_potential,
)

P = FieldParams()


def test_table2_defaults():
    assert (P.xi, P.eta, P.rho0_cells) == (15.2, 4.5, 2.0)


def test_attraction_eq4_and_force_eq5_is_minus_gradient():
    q, goal = np.array([1.0, 2.0]), np.array([4.0, 6.0])
    assert attractive_potential(5.0, P.xi) == pytest.approx(0.5 * 15.2 * 25)
    h = 1e-6
    u = lambda p: attractive_potential(np.linalg.norm(p - goal), P.xi)  # noqa: E731
    grad = np.array([(u(q + [h, 0]) - u(q - [h, 0])) / (2 * h), (u(q + [0, h]) - u(q - [0, h])) / (2 * h)])
    assert attractive_force(goal - q, P.xi) == pytest.approx(-grad, rel=1e-5)


def test_repulsion_eq6_zero_outside_rho0_and_force_eq7_is_minus_gradient():
    assert repulsive_potential(2.5, P.rho0_cells, P.eta) == 0.0
    assert repulsive_potential(1.0, 2.0, 4.5) == pytest.approx(0.5 * 4.5 * (1 - 0.5) ** 2)
    obs = np.array([0.0, 0.0])
    q = np.array([0.6, 0.8])
    u = lambda p: repulsive_potential(np.linalg.norm(p - obs), P.rho0_cells, P.eta)  # noqa: E731
    h = 1e-6
    grad = np.array([(u(q + [h, 0]) - u(q - [h, 0])) / (2 * h), (u(q + [0, h]) - u(q - [0, h])) / (2 * h)])
    assert repulsive_force(q - obs, P.rho0_cells, P.eta) == pytest.approx(-grad, rel=1e-5)


def test_goal_weighted_repulsion_vanishes_at_goal_eq12():
    # a goal cell next to a rock: the classic field is positive there, Eq. (12) is zero
    assert repulsive_potential(0.5, P.rho0_cells, P.eta) > 0
    assert goal_weighted_repulsive_potential(0.5, 0.0, P.rho0_cells, P.eta) == 0.0
    rho_goal = np.linspace(0.0, 5.0, 11)
    u = lsda_total_potential(attractive_potential(rho_goal, P.xi),
                             goal_weighted_repulsive_potential(0.5, rho_goal, P.rho0_cells, P.eta), 0.0)
    assert u[0] == 0.0 and np.all(np.diff(u) > 0)  # the goal is the global minimum


def test_virtual_potential_eq11_only_when_status_true():
    assert virtual_potential(3.0, P.xi, False) == 0.0
    assert virtual_potential(3.0, P.xi, True) == pytest.approx(0.5 * 15.2 * 9)


def test_field_params_validated():
    with pytest.raises(ValueError):
        FieldParams(rho0_cells=0.0)
