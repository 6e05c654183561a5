"""Mutation gaps of uavgames.linalg.lyapunov (issue 13): the relative residual by its definition (a zero and a
small denominator included), the empty system, the singularity rule ``min |l_i + l_j| <= sep_tol max(1, |l|)``
at and around its boundary, and ``res <= rtol`` at rtol = 0 (diagonal systems solved by hand)."""

from __future__ import annotations

import numpy as np
import pytest

from uavgames.errors import LyapunovError
from uavgames.linalg import lyapunov_residual, solve_lyapunov


def _by_definition(A, X, Q):
    R = A.T @ X + X @ A + Q
    return np.linalg.norm(R) / (2 * np.linalg.norm(A) * np.linalg.norm(X) + np.linalg.norm(Q))


def test_residual_is_relative_to_2_norm_A_norm_X_plus_norm_Q():
    # A = diag(3, 0): ||A|| = 3; X = diag(2, 0) + offdiag 1: ||X|| = sqrt 6; Q = I: ||Q|| = sqrt 2
    A = np.diag([3.0, 0.0])
    X = np.array([[2.0, 1.0], [1.0, 0.0]])
    Q = np.eye(2)
    R = np.array([[13.0, 3.0], [3.0, 1.0]])  # A'X + XA + Q by hand
    np.testing.assert_array_equal(A.T @ X + X @ A + Q, R)
    expected = np.sqrt(13.0**2 + 2 * 9 + 1) / (2 * 3 * np.sqrt(6.0) + np.sqrt(2.0))
    assert lyapunov_residual(A, X, Q) == pytest.approx(expected, rel=1e-14)


def test_residual_with_a_denominator_below_one_is_still_relative():
    A = 0.1 * np.eye(2)
    X = 0.2 * np.eye(2)
    Q = 0.05 * np.eye(2)
    # R = (0.04 + 0.05) I; denom = 2 * 0.1 sqrt2 * 0.2 sqrt2 + 0.05 sqrt2 = 0.08 + 0.0707 < 1
    expected = 0.09 * np.sqrt(2) / (0.08 + 0.05 * np.sqrt(2))
    assert lyapunov_residual(A, X, Q) == pytest.approx(expected, rel=1e-14)
    assert lyapunov_residual(A, X, Q) == pytest.approx(_by_definition(A, X, Q), rel=1e-14)


def test_residual_with_a_zero_denominator_is_the_absolute_one():
    # denom = 0 needs Q = 0 and A = 0 or X = 0, and then the residual is 0 too
    z = np.zeros((2, 2))
    assert lyapunov_residual(z, np.eye(2), z) == 0.0
    assert lyapunov_residual(np.eye(2), z, z) == 0.0


def test_empty_system():
    X = solve_lyapunov(np.zeros((0, 0)), np.zeros((0, 0)))
    assert X.shape == (0, 0)


def test_the_singularity_test_is_inclusive_at_its_bound():
    # A = diag(-1, 2): sums -2, 1, 4; min |sum| = 1 = sep_tol * max(1, 2) for sep_tol = 0.5 -> singular
    with pytest.raises(LyapunovError, match=r"is singular: eigenvalues"):
        solve_lyapunov(np.diag([-1.0, 2.0]), np.eye(2), sep_tol=0.5)
    # just below the bound it is solved: x_ii = -q_ii / (2 a_i)
    X = solve_lyapunov(np.diag([-1.0, 2.0]), np.eye(2), sep_tol=0.49)
    np.testing.assert_allclose(X, np.diag([0.5, -0.25]), rtol=1e-14, atol=1e-15)


def test_the_singularity_bound_scales_with_the_largest_eigenvalue():
    # A = diag(-10, 10.5): min |sum| = 0.5 <= 0.1 * 10.5 -> singular (0.1 / 10.5 or 0.1 * 1 would not be)
    with pytest.raises(LyapunovError, match=r"is singular: eigenvalues"):
        solve_lyapunov(np.diag([-10.0, 10.5]), np.eye(2), sep_tol=0.1)
    # A = diag(-1, 1.15): min |sum| = 0.15 > 0.1 * max(1, 1.15) = 0.115 -> solved (a scale of 2 would reject it)
    X = solve_lyapunov(np.diag([-1.0, 1.15]), np.eye(2), sep_tol=0.1)
    np.testing.assert_allclose(X, np.diag([0.5, -1 / 2.3]), rtol=1e-14, atol=1e-15)


def test_an_exact_solution_passes_rtol_zero():
    # 2 a x + q = 0 with a = -1, q = 2: x = 1, residual exactly 0 <= 0
    np.testing.assert_array_equal(solve_lyapunov(-1.0, 2.0, rtol=0.0), [[1.0]])
