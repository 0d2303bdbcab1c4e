"""Tests of stereotrack.pseudoinverse: weighted, damped J+ and the null-space projector."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from stereotrack.pseudoinverse import GRAM_RTOL, RANK_RTOL, weighted_pseudoinverse

FAST = settings(max_examples=60, deadline=None)

seeds = st.integers(0, 2**32 - 1)


def _matrix(rng, m, n, singular_values):
    """An m x n matrix with the given singular values (random orthogonal factors)."""
    U, _ = np.linalg.qr(rng.normal(size=(m, m)))
    V, _ = np.linalg.qr(rng.normal(size=(n, n)))
    S = np.zeros((m, n))
    k = len(singular_values)
    S[:k, :k] = np.diag(singular_values)
    return U @ S @ V.T


def _weights(rng, n):
    return np.exp(rng.uniform(-2.0, 2.0, size=n))  # W diagonal, 0.14 .. 7.4


@FAST
@given(seeds, st.integers(3, 8))
def test_full_rank_two_rows_unweighted(seed, n):
    rng = np.random.default_rng(seed)
    Jt = rng.normal(size=(2, n))
    pi = weighted_pseudoinverse(Jt, np.ones(n))
    np.testing.assert_allclose(Jt @ pi.J_pinv, np.eye(2), atol=1e-10)
    np.testing.assert_allclose(pi.J_pinv, np.linalg.pinv(Jt), atol=1e-10)
    N = pi.projector
    np.testing.assert_allclose(Jt @ N, 0.0, atol=1e-10)
    np.testing.assert_allclose(N @ N, N, atol=1e-10)
    np.testing.assert_allclose(N, N.T, atol=1e-10)  # orthogonal projector when unweighted
    assert pi.damping == 0.0
    assert pi.sigma_min == pytest.approx(np.linalg.svd(Jt, compute_uv=False)[-1], rel=1e-6)


@FAST
@given(seeds, st.integers(3, 8))
def test_full_rank_two_rows_weighted(seed, n):
    """J+ = W^-1 Jt^T (Jt W^-1 Jt^T)^-1, which minimizes q_dot^T W q_dot (eq 6, weighted)."""
    rng = np.random.default_rng(seed)
    Jt = rng.normal(size=(2, n))
    w = _weights(rng, n)
    pi = weighted_pseudoinverse(Jt, 1.0 / np.sqrt(w))
    W_inv = np.diag(1.0 / w)
    expected = W_inv @ Jt.T @ np.linalg.inv(Jt @ W_inv @ Jt.T)
    np.testing.assert_allclose(pi.J_pinv, expected, atol=1e-9 * np.abs(expected).max())
    np.testing.assert_allclose(Jt @ pi.J_pinv, np.eye(2), atol=1e-10)
    N = pi.projector
    np.testing.assert_allclose(Jt @ N, 0.0, atol=1e-10)
    np.testing.assert_allclose(N @ N, N, atol=1e-9)
    # minimum weighted norm: adding any null-space motion costs more
    v = rng.normal(size=2)
    q_dot = pi.J_pinv @ v
    other = q_dot + N @ rng.normal(size=n)
    assert q_dot @ (w * q_dot) <= other @ (w * other) + 1e-12


@FAST
@given(seeds, st.integers(4, 8))
def test_three_rows_full_rank(seed, n):
    rng = np.random.default_rng(seed)
    Jt = rng.normal(size=(3, n))
    w = _weights(rng, n)
    pi = weighted_pseudoinverse(Jt, 1.0 / np.sqrt(w))
    np.testing.assert_allclose(Jt @ pi.J_pinv, np.eye(3), atol=1e-9)
    np.testing.assert_allclose(Jt @ pi.projector, 0.0, atol=1e-9)


@FAST
@given(seeds, st.integers(3, 8), st.sampled_from([2, 3]))
def test_three_rows_rank_two_like_eq_9(seed, n, m_extra):
    """A rank-2 task with more rows (eq 9): finite, Moore-Penrose, Jt N = 0."""
    rng = np.random.default_rng(seed)
    m = 1 + m_extra
    Jt = _matrix(rng, m, n, rng.uniform(0.5, 2.0, size=2))
    pi = weighted_pseudoinverse(Jt, np.ones(n))
    assert np.all(np.isfinite(pi.J_pinv)) and np.all(np.isfinite(pi.projector))
    np.testing.assert_allclose(pi.J_pinv, np.linalg.pinv(Jt, rcond=1e-9), atol=1e-9)
    np.testing.assert_allclose(Jt @ pi.J_pinv @ Jt, Jt, atol=1e-10)
    np.testing.assert_allclose(Jt @ pi.projector, 0.0, atol=1e-10)
    assert pi.sigma_min > 0.4  # the last kept singular value, not the dropped ~1e-16


@pytest.mark.parametrize("m", [2, 3])
@FAST
@given(seed=seeds, n=st.integers(3, 8))
def test_rank_deficient_is_finite(m, seed, n):
    rng = np.random.default_rng(seed)
    for Jt in (
        _matrix(rng, m, n, [1.3]),
        np.zeros((m, n)),
        np.outer(rng.normal(size=m), rng.normal(size=n)),
    ):
        for damping_max, threshold in ((0.0, 0.0), (0.05, 0.01)):
            pi = weighted_pseudoinverse(
                Jt, np.ones(n), damping_max=damping_max, damping_threshold=threshold
            )
            assert np.all(np.isfinite(pi.J_pinv)) and np.all(np.isfinite(pi.projector))
            assert np.isfinite(pi.sigma_min)
            if m == 2:  # (m > 2 reports the last kept singular value, eq 9's rank 2)
                assert pi.sigma_min <= 1e-9
            np.testing.assert_allclose(Jt @ pi.projector, 0.0, atol=1e-9)
            if damping_max == 0.0:
                np.testing.assert_allclose(pi.J_pinv, np.linalg.pinv(Jt, rcond=1e-9), atol=1e-9)


@FAST
@given(seeds, st.integers(3, 8), st.floats(-16.0, -4.0), st.booleans())
def test_two_rows_nearly_rank_one(seed, n, log_ratio, weighted):
    """Close to rank one the 2x2 Gram inverse is inaccurate (G squares the condition number):
    J+ must still be the (rank-revealing) pseudoinverse and Jt N = 0."""
    rng = np.random.default_rng(seed)
    Jt = _matrix(rng, 2, n, [1.0, 10.0**log_ratio])
    d = 1.0 / np.sqrt(_weights(rng, n)) if weighted else np.ones(n)
    pi = weighted_pseudoinverse(Jt, d)
    Js_pinv = np.linalg.pinv(Jt * d, rcond=RANK_RTOL)
    expected = d[:, None] * Js_pinv
    np.testing.assert_allclose(
        pi.J_pinv, expected, rtol=0, atol=1e-6 * max(1.0, np.abs(expected).max())
    )
    np.testing.assert_allclose(Jt @ pi.projector, 0.0, atol=1e-6)
    np.testing.assert_allclose(pi.projector @ pi.projector, pi.projector, atol=1e-6)


@FAST
@given(seeds, st.integers(3, 8), st.floats(0.0, 1.0))
def test_damping_only_below_threshold(seed, n, ratio):
    rng = np.random.default_rng(seed)
    threshold, damping_max = 0.01, 0.05
    sigma_min = threshold * (1.0 + 1e-9 + 10.0 * ratio)  # above the threshold
    Jt = _matrix(rng, 2, n, [1.7, sigma_min])
    pi = weighted_pseudoinverse(
        Jt, np.ones(n), damping_max=damping_max, damping_threshold=threshold
    )
    assert pi.damping == 0.0
    np.testing.assert_allclose(Jt @ pi.J_pinv, np.eye(2), atol=1e-9)


@FAST
@given(seeds, st.integers(3, 8), st.floats(-12.0, -2.0001))
def test_damping_engages_below_threshold_and_bounds_pinv(seed, n, log_sigma):
    rng = np.random.default_rng(seed)
    threshold, damping_max = 0.01, 0.05
    sigma_min = 10.0**log_sigma
    Jt = _matrix(rng, 2, n, [1.7, sigma_min])
    pi = weighted_pseudoinverse(
        Jt, np.ones(n), damping_max=damping_max, damping_threshold=threshold
    )
    lam2 = damping_max**2 * (1.0 - (sigma_min / threshold) ** 2)
    assert pi.damping == pytest.approx(np.sqrt(lam2), rel=1e-6)
    assert pi.damping > 0.0
    # J+ = Jt^T (Jt Jt^T + lambda^2 I)^-1, and |J+| <= 1/threshold (damping_max >= threshold)
    expected = Jt.T @ np.linalg.inv(Jt @ Jt.T + pi.damping**2 * np.eye(2))
    np.testing.assert_allclose(pi.J_pinv, expected, atol=1e-9 * np.abs(expected).max())
    norm = np.linalg.norm(pi.J_pinv, 2)
    assert norm <= 1.0 / threshold * (1.0 + 1e-9)
    assert norm < 1.0 / sigma_min  # the undamped pseudoinverse would be larger
    # the projector stays the undamped one: still annihilated by Jt, to eps kappa^2 for the 2x2
    # closed form (kappa < 1 / GRAM_RTOL) and eps kappa for the SVD
    kappa = 1.7 / sigma_min
    tol = 1e-10 + 2e-16 * min(kappa**2, 2.0 / GRAM_RTOL**2) + 1e-15 * kappa
    np.testing.assert_allclose(Jt @ pi.projector, 0.0, atol=tol)


def test_damping_off_by_default():
    rng = np.random.default_rng(0)
    Jt = _matrix(rng, 2, 6, [1.0, 1e-6])
    pi = weighted_pseudoinverse(Jt, np.ones(6))
    assert pi.damping == 0.0
    np.testing.assert_allclose(Jt @ pi.J_pinv, np.eye(2), atol=1e-6)


@pytest.mark.parametrize("m", [2, 3])
@FAST
@given(seed=seeds, n=st.integers(4, 8), data=st.data())
def test_removed_joints(m, seed, n, data):
    """sqrt_w_inv = 0 takes a joint out: zero rows of J+, zero rows and columns of N."""
    rng = np.random.default_rng(seed)
    removed = data.draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=n - m, unique=True))
    Jt = rng.normal(size=(m, n))
    d = np.sqrt(1.0 / _weights(rng, n))
    d[removed] = 0.0
    s = np.linalg.svd(Jt * d, compute_uv=False)
    assume(s[-1] > 1e-3 * s[0])  # the remaining joints span the task (accuracy: eps kappa^2)
    pi = weighted_pseudoinverse(Jt, d)
    np.testing.assert_array_equal(pi.J_pinv[removed], 0.0)
    np.testing.assert_array_equal(pi.projector[removed], 0.0)
    np.testing.assert_allclose(pi.projector[:, removed], 0.0, atol=1e-12)
    np.testing.assert_allclose(Jt @ pi.J_pinv, np.eye(m), atol=1e-9)
    np.testing.assert_allclose(Jt @ pi.projector, 0.0, atol=1e-9)  # held joints do not leak
    np.testing.assert_allclose(pi.projector @ pi.projector, pi.projector, atol=1e-9)
    # the free block is the pseudoinverse of the reduced problem
    free = np.setdiff1d(np.arange(n), removed)
    reduced = weighted_pseudoinverse(Jt[:, free], d[free])
    np.testing.assert_allclose(pi.J_pinv[free], reduced.J_pinv, atol=1e-9)
    np.testing.assert_allclose(pi.projector[np.ix_(free, free)], reduced.projector, atol=1e-9)


def test_all_joints_removed_is_zero():
    Jt = np.arange(12.0).reshape(2, 6)
    pi = weighted_pseudoinverse(Jt, np.zeros(6), damping_max=0.05, damping_threshold=0.01)
    np.testing.assert_array_equal(pi.J_pinv, 0.0)
    np.testing.assert_array_equal(pi.projector, 0.0)


def test_rank_tolerance_is_relative():
    """Scaling Jt does not change which singular values count as zero."""
    rng = np.random.default_rng(3)
    Jt = _matrix(rng, 3, 6, [1.0, 0.5, 0.1 * RANK_RTOL])
    for scale in (1e-6, 1.0, 1e6):
        pi = weighted_pseudoinverse(scale * Jt, np.ones(6))
        assert np.linalg.matrix_rank(pi.J_pinv, tol=1e-3 / scale) == 2
