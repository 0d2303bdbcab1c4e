"""The priority-switched solve: optimality (KKT) on random problems, soft rows, edge cases."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from stereotrack.collision import solve_bounded_least_squares
from stereotrack.errors import InvalidInputError


def _objective(C, r, g, mu, u):  # noqa: ANN001, ANN202
    return 0.5 * float(np.sum((C @ u - r) ** 2)) + 0.5 * mu * float(np.sum((u - g) ** 2))


def _brute_force(C, r, g, mu, G, h):  # noqa: ANN001, ANN202
    """The best feasible point over every active set (hard rows only, small problems)."""
    n = g.size
    H = C.T @ C + mu * np.eye(n)
    f = C.T @ r + mu * g
    best, best_u = np.inf, None
    for k in range(G.shape[0] + 1):
        for rows in itertools.combinations(range(G.shape[0]), k):
            A = G[list(rows)]
            K = np.block([[H, A.T], [A, np.zeros((k, k))]])
            try:
                sol = np.linalg.solve(K, np.concatenate([f, h[list(rows)]]))
            except np.linalg.LinAlgError:
                continue
            u = sol[:n]
            if np.all(G @ u >= h - 1e-9):
                val = _objective(C, r, g, mu, u)
                if val < best:
                    best, best_u = val, u
    return best_u


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 100_000))
def test_random_problems_are_solved_to_optimality(seed):
    rng = np.random.default_rng(seed)
    n = 6
    C = rng.normal(size=(2, n))
    r = rng.normal(size=2)
    g = rng.normal(size=n)
    m = int(rng.integers(1, 5))
    G = rng.normal(size=(m, n))
    h = rng.normal(size=m)
    sol = solve_bounded_least_squares(C, r, g, G, h, np.zeros(m, dtype=bool), mu=1e-2, rho=1e6)
    assert sol.converged
    # KKT: feasibility, dual feasibility, complementarity, stationarity
    assert np.all(sol.slack >= -1e-7)
    assert np.all(sol.multipliers >= 0)
    assert np.all(np.abs(sol.multipliers * sol.slack) <= 1e-7)
    grad = C.T @ (C @ sol.u - r) + 1e-2 * (sol.u - g) - G.T @ sol.multipliers
    np.testing.assert_allclose(grad, 0.0, atol=1e-6)
    ref = _brute_force(C, r, g, 1e-2, G, h)
    np.testing.assert_allclose(sol.u, ref, atol=1e-6)


def test_without_rows_it_is_regularized_least_squares():
    C = np.array([[1.0, 0.0, 0.0]])
    sol = solve_bounded_least_squares(C, np.array([2.0]), np.array([0.0, 1.0, 0.0]),
                                      np.zeros((0, 3)), np.zeros(0), np.zeros(0, dtype=bool),
                                      mu=1e-6)
    np.testing.assert_allclose(sol.u, [2.0, 1.0, 0.0], atol=1e-5)


def test_conflicting_soft_rows_are_met_in_the_least_squares_sense():
    """u1 >= 1 and -u1 >= 1 cannot both hold: a compromise, no exception, no blow-up."""
    G = np.array([[1.0, 0.0], [-1.0, 0.0]])
    sol = solve_bounded_least_squares(np.zeros((0, 2)), np.zeros(0), np.zeros(2), G,
                                      np.array([1.0, 1.0]), np.array([True, True]))
    assert sol.converged
    assert abs(sol.u[0]) < 1e-6
    np.testing.assert_allclose(sol.slack, [-1.0, -1.0], atol=1e-5)


def test_a_soft_row_yields_to_a_hard_bound():
    """Wanting u >= 2 (soft) with u <= 1 (hard): u = 1."""
    G = np.array([[1.0], [-1.0]])
    sol = solve_bounded_least_squares(np.zeros((0, 1)), np.zeros(0), np.zeros(1), G,
                                      np.array([2.0, -1.0]), np.array([True, False]))
    assert sol.u[0] == pytest.approx(1.0, abs=1e-5)


def test_bad_weights_are_refused():
    with pytest.raises(InvalidInputError):
        solve_bounded_least_squares(np.zeros((0, 1)), np.zeros(0), np.zeros(1), np.zeros((0, 1)),
                                    np.zeros(0), np.zeros(0, dtype=bool), mu=0.0)
