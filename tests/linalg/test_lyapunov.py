"""Tests of solve_lyapunov (convention A'X + XA + Q = 0) and of the shared checks."""

from __future__ import annotations

import control
import numpy as np
import pytest
import scipy.linalg as sla

from uavgames.errors import LyapunovError, NotFiniteError, NotPositiveDefiniteError, ShapeError
from uavgames.linalg import (
    as_matrix,
    as_positive_scalar,
    as_square,
    as_vector,
    is_hurwitz,
    lyapunov_residual,
    require_pd,
    require_psd,
    solve_lyapunov,
    spectral_abscissa,
)


def random_hurwitz(rng, n, margin=0.5):
    A = rng.standard_normal((n, n))
    alpha = np.max(np.linalg.eigvals(A).real)
    return A - (alpha + margin) * np.eye(n)


def kron_solve(A, Q):
    """Independent oracle: (I kron A' + A' kron I) vec X = -vec Q."""
    n = A.shape[0]
    M = np.kron(np.eye(n), A.T) + np.kron(A.T, np.eye(n))
    x = np.linalg.solve(M, -Q.flatten(order="F"))
    return x.reshape((n, n), order="F")


def test_scalar_convention():
    # 2 a x + q = 0 with a = -1, q = 2  ->  x = 1
    np.testing.assert_allclose(solve_lyapunov(-1.0, 2.0), [[1.0]], rtol=1e-15)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("n", [1, 2, 4, 7])
def test_random_hurwitz_matches_kronecker_and_control(seed, n):
    rng = np.random.default_rng(seed)
    A = random_hurwitz(rng, n)
    M = rng.standard_normal((n, n))
    Q = M @ M.T + 0.1 * np.eye(n)
    X = solve_lyapunov(A, Q)
    np.testing.assert_allclose(X, kron_solve(A, Q), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(X, control.lyap(A.T, Q), rtol=1e-9, atol=1e-12)
    assert np.array_equal(X, X.T)
    assert np.linalg.eigvalsh(X)[0] > 0  # Hurwitz A, Q > 0 => X > 0
    assert lyapunov_residual(A, X, Q) <= 1e-12
    np.testing.assert_allclose(A.T @ X + X @ A, -Q, atol=1e-9 * np.linalg.norm(Q))


def test_integral_representation():
    # X = int_0^inf exp(A't) Q exp(At) dt for Hurwitz A (adaptive quadrature)
    from scipy.integrate import quad_vec

    A = np.array([[-1.0, 2.0], [0.0, -3.0]])
    Q = np.array([[2.0, 1.0], [1.0, 1.0]])
    X_int, _ = quad_vec(lambda t: sla.expm(A.T * t) @ Q @ sla.expm(A * t), 0.0, np.inf, epsrel=1e-12)
    np.testing.assert_allclose(solve_lyapunov(A, Q), X_int, rtol=1e-9)


def test_nonsymmetric_q_is_solved_as_given():
    rng = np.random.default_rng(11)
    A = random_hurwitz(rng, 4)
    Q = rng.standard_normal((4, 4))
    X = solve_lyapunov(A, Q)
    np.testing.assert_allclose(X, kron_solve(A, Q), rtol=1e-9, atol=1e-12)


def test_non_hurwitz_but_nonsingular():
    A = np.diag([1.0, 2.0])
    X = solve_lyapunov(A, np.eye(2))
    np.testing.assert_allclose(X, np.diag([-0.5, -0.25]), rtol=1e-14)


@pytest.mark.parametrize(
    "A",
    [
        np.diag([1.0, -1.0]),  # lambda_1 + lambda_2 = 0
        np.array([[0.0, 1.0], [-1.0, 0.0]]),  # +-j
        np.zeros((3, 3)),
        np.diag([-2.0, 3.0, 2.0]),
    ],
)
def test_singular_equation_raises(A):
    with pytest.raises(LyapunovError, match="singular.*sum to"):
        solve_lyapunov(A, np.eye(A.shape[0]))


def test_solver_failures_are_caught(monkeypatch):
    A = -np.eye(2)
    monkeypatch.setattr(sla, "solve_continuous_lyapunov", lambda a, q: np.full((2, 2), np.nan))
    with pytest.raises(LyapunovError, match="NaN"):
        solve_lyapunov(A, np.eye(2))
    monkeypatch.setattr(sla, "solve_continuous_lyapunov", lambda a, q: np.eye(2) * 7.0)
    with pytest.raises(LyapunovError, match="residual"):
        solve_lyapunov(A, np.eye(2))

    def boom(a, q):
        raise np.linalg.LinAlgError("boom")

    monkeypatch.setattr(sla, "solve_continuous_lyapunov", boom)
    with pytest.raises(LyapunovError, match="boom"):
        solve_lyapunov(A, np.eye(2))


def test_lyapunov_validation():
    with pytest.raises(ShapeError, match="square"):
        solve_lyapunov(np.ones((2, 3)), np.eye(2))
    with pytest.raises(ShapeError, match="Q must be 2x2"):
        solve_lyapunov(-np.eye(2), np.eye(3))
    with pytest.raises(NotFiniteError, match=r"A contains NaN or infinity at index \(0, 1\)"):
        solve_lyapunov(np.array([[-1.0, np.nan], [0.0, -1.0]]), np.eye(2))
    with pytest.raises(NotFiniteError, match="Q contains"):
        solve_lyapunov(-np.eye(2), np.array([[1.0, 0.0], [0.0, np.inf]]))


# ------------------------------------------------------------------ checks
def test_as_matrix():
    assert as_matrix("X", 3.0).shape == (1, 1)
    X = np.arange(6).reshape(2, 3)
    Y = as_matrix("X", X, (2, None))
    assert Y.dtype == np.float64 and Y.shape == (2, 3)
    Y[0, 0] = 99
    assert X[0, 0] == 0  # a copy
    with pytest.raises(ShapeError, match=r"column vector use np.reshape"):
        as_matrix("B", [1.0, 2.0])
    with pytest.raises(ShapeError, match="3 rows instead of 2|2 rows instead of 3"):
        as_matrix("B", np.ones((2, 1)), (3, None))
    with pytest.raises(ShapeError, match="columns"):
        as_matrix("B", np.ones((2, 1)), (2, 2))
    with pytest.raises(ShapeError, match="2-D"):
        as_matrix("T", np.ones((2, 2, 2)))
    with pytest.raises(ShapeError, match="numeric"):
        as_matrix("S", [["a", "b"]])
    with pytest.raises(NotFiniteError):
        as_matrix("X", [[np.inf]])
    with pytest.raises(ShapeError, match="square"):
        as_square("A", np.ones((2, 3)))
    with pytest.raises(ShapeError, match="must be 3x3"):
        as_square("A", np.eye(2), 3)
    assert as_vector("x", [1, 2, 3], 3).shape == (3,)
    with pytest.raises(ShapeError, match="length 2"):
        as_vector("x", [1, 2, 3], 2)
    with pytest.raises(ShapeError, match="1-D"):
        as_vector("x", np.eye(2))
    assert as_positive_scalar("g", 2) == 2.0
    with pytest.raises(ShapeError, match="scalar"):
        as_positive_scalar("g", [1.0, 2.0])


def test_definiteness_checks():
    np.testing.assert_array_equal(require_psd("Q", np.zeros((2, 2))), np.zeros((2, 2)))
    require_pd("R", np.eye(2))
    with pytest.raises(NotPositiveDefiniteError, match="positive definite"):
        require_pd("R", np.diag([1.0, 0.0]))
    with pytest.raises(NotPositiveDefiniteError, match="semidefinite"):
        require_psd("Q", np.diag([1.0, -1e-3]))
    with pytest.raises(NotPositiveDefiniteError, match="symmetric"):
        require_psd("Q", np.array([[1.0, 1.0], [0.0, 1.0]]))


def test_is_hurwitz():
    assert is_hurwitz(-np.eye(2))
    assert not is_hurwitz(np.zeros((2, 2)))
    assert not is_hurwitz(np.array([[0.0, 1.0], [-1.0, 0.0]]))
    assert is_hurwitz(np.diag([-1.0, -2.0]), margin=0.5)
    assert not is_hurwitz(np.diag([-1.0, -2.0]), margin=1.0)
    assert spectral_abscissa(np.diag([-1.0, 3.0])) == pytest.approx(3.0)
