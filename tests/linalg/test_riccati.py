"""Tests of the verified (game) Riccati solvers and the Kleinman iteration."""

from __future__ import annotations

import dataclasses

import control
import numpy as np
import pytest
import scipy.linalg as sla

from uavgames.errors import (
    ConvergenceError,
    NotFiniteError,
    NotPositiveDefiniteError,
    NotStabilizableError,
    NotStabilizingError,
    RiccatiError,
    ShapeError,
)
from uavgames.linalg import (
    gare_residual,
    hamiltonian_matrix,
    kleinman,
    solve_gare,
    solve_gare_hamiltonian,
)

SOLVERS = [solve_gare, solve_gare_hamiltonian]


# ----------------------------------------------------------------- helpers
def random_system(seed: int, n: int, m: int, q: int = 1):
    """Random (generically controllable) system with SPD weights."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    B = rng.standard_normal((n, m))
    D = rng.standard_normal((n, q))
    M = rng.standard_normal((n, n))
    Q = M @ M.T / n + 0.1 * np.eye(n)
    Rm = rng.standard_normal((m, m))
    R = Rm @ Rm.T / m + np.eye(m)
    return A, B, Q, R, D


def solvable(A, B, Q, R, D, gamma) -> bool:
    try:
        solve_gare_hamiltonian(A, B, Q, R, D, gamma)
    except RiccatiError:
        return False
    return True


def critical_gamma(A, B, Q, R, D, rel=1e-6) -> float:
    """gamma* by bisection on the existence of a stabilizing PSD solution."""
    hi = 1.0
    while not solvable(A, B, Q, R, D, hi):
        hi *= 2.0
    lo = hi / 2.0
    while solvable(A, B, Q, R, D, lo) and lo > 1e-8:
        hi, lo = lo, lo / 2.0
    while hi - lo > rel * hi:
        mid = 0.5 * (lo + hi)
        if solvable(A, B, Q, R, D, mid):
            hi = mid
        else:
            lo = mid
    return hi


def rel_diff(X, Y) -> float:
    return float(np.linalg.norm(X - Y) / max(np.linalg.norm(Y), 1e-300))


CASES = [(seed, n, m) for seed, (n, m) in enumerate([(1, 1), (2, 1), (3, 1), (3, 2), (4, 2), (5, 3), (6, 2), (8, 3)])]


# ------------------------------------------------------------------- CARE
@pytest.mark.parametrize("seed,n,m", CASES)
def test_care_matches_scipy_control_and_hamiltonian(seed, n, m):
    A, B, Q, R, _ = random_system(seed, n, m)
    sol = solve_gare(A, B, Q, R)
    ham = solve_gare_hamiltonian(A, B, Q, R)
    X_ctrl, _, G_ctrl = control.care(A, B, Q, R)
    X_sp = sla.solve_continuous_are(A, B, Q, R)
    assert sol.residual <= 1e-9 and ham.residual <= 1e-9
    assert gare_residual(A, B, Q, R, sol.P) <= 1e-9
    for X in (ham.P, X_ctrl, X_sp):
        assert rel_diff(sol.P, X) <= 1e-9
    assert rel_diff(sol.K, np.asarray(G_ctrl)) <= 1e-9
    assert sol.L is None and sol.gamma is None and not sol.is_game
    assert sol.method == "scipy" and ham.method == "hamiltonian"
    np.testing.assert_allclose(sol.K, np.linalg.solve(R, B.T @ sol.P), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(sol.A_cl, A - B @ sol.K, rtol=1e-12, atol=1e-12)
    assert np.all(sol.eigenvalues.real < 0)
    np.testing.assert_allclose(np.sort(sol.eigenvalues.real), np.sort(np.linalg.eigvals(A - B @ sol.K).real), atol=1e-9)
    assert np.all(np.diff(sol.eigenvalues.real) >= 0)  # sorted by real part
    assert np.array_equal(sol.P, sol.P.T)
    assert np.linalg.eigvalsh(sol.P)[0] > 0  # Q > 0 => P > 0


@pytest.mark.parametrize("a,q,r", [(1.0, 1.0, 1.0), (-2.0, 3.0, 0.5), (0.0, 1.0, 2.0), (5.0, 0.1, 10.0)])
def test_scalar_care_analytic(a, q, r):
    # 2 a p - p^2 / r + q = 0  =>  p = r (a + sqrt(a^2 + q / r)),  A_cl = -sqrt(a^2 + q / r)
    p = r * (a + np.sqrt(a * a + q / r))
    for solver in SOLVERS:
        sol = solver(a, 1.0, q, r)
        assert sol.P.shape == (1, 1)
        np.testing.assert_allclose(sol.P[0, 0], p, rtol=1e-12)
        np.testing.assert_allclose(sol.A_cl[0, 0], -np.sqrt(a * a + q / r), rtol=1e-12)


def test_stable_uncontrollable_mode_is_fine():
    A = np.diag([-1.0, 1.0])
    B = np.array([[0.0], [1.0]])
    sol = solve_gare(A, B, np.eye(2), np.eye(1))
    # decoupled: P = diag(1/2, 1 + sqrt(2))
    np.testing.assert_allclose(sol.P, np.diag([0.5, 1 + np.sqrt(2)]), atol=1e-12)
    np.testing.assert_allclose(solve_gare_hamiltonian(A, B, np.eye(2), np.eye(1)).P, sol.P, atol=1e-12)


def test_care_with_singular_psd_q():
    # Q = C'C of rank 1 with (C, A) observable: P > 0 still
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    C = np.array([[1.0, 0.0]])
    sol = solve_gare(A, B, C.T @ C, np.eye(1))
    # double integrator: P = [[sqrt2, 1], [1, sqrt2]]
    np.testing.assert_allclose(sol.P, [[np.sqrt(2), 1.0], [1.0, np.sqrt(2)]], atol=1e-12)


# ------------------------------------------------------------------- GARE
@pytest.mark.parametrize("seed,n,m", CASES[1:])
@pytest.mark.parametrize("factor", [1.2, 3.0])
def test_gare_matches_hamiltonian_and_slycot(seed, n, m, factor):
    A, B, Q, R, D = random_system(100 + seed, n, m, q=2)
    gamma = factor * critical_gamma(A, B, Q, R, D)
    sol = solve_gare(A, B, Q, R, D, gamma)
    ham = solve_gare_hamiltonian(A, B, Q, R, D, gamma)
    R_aug = sla.block_diag(R, -(gamma**2) * np.eye(D.shape[1]))
    X_ctrl, _, _ = control.care(A, np.hstack([B, D]), Q, R_aug, method="slycot")
    assert sol.residual <= 1e-9 and ham.residual <= 1e-9
    assert rel_diff(sol.P, ham.P) <= 1e-8
    assert rel_diff(sol.P, X_ctrl) <= 1e-8
    np.testing.assert_allclose(sol.L, D.T @ sol.P / gamma**2, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(sol.A_cl, A - B @ sol.K + D @ sol.L, rtol=1e-10, atol=1e-10)
    assert np.all(sol.eigenvalues.real < 0)
    assert sol.is_game and sol.gamma == gamma
    # the game P dominates the CARE P (the disturbance only adds cost)
    care = solve_gare(A, B, Q, R)
    assert np.linalg.eigvalsh(sol.P - care.P)[0] >= -1e-9 * np.linalg.norm(sol.P)
    # below gamma* both solvers must refuse
    with pytest.raises(RiccatiError, match="gamma"):
        solve_gare(A, B, Q, R, D, 0.9 * gamma / factor)
    with pytest.raises(RiccatiError, match="gamma"):
        solve_gare_hamiltonian(A, B, Q, R, D, 0.9 * gamma / factor)


def test_gare_tends_to_care_for_large_gamma():
    A, B, Q, R, D = random_system(7, 4, 2)
    care = solve_gare(A, B, Q, R)
    game = solve_gare(A, B, Q, R, D, 1e4)
    assert rel_diff(game.P, care.P) < 1e-6


# -------------------------------------------------- scalar game, gamma* = 1
def scalar_stabilizing_root(gamma: float) -> float:
    """Stabilizing root of (1 - gamma^-2) p^2 - 2 p - 1 = 0 (A=B=D=Q=R=1)."""
    c = 1.0 - gamma**-2
    return (1.0 + np.sqrt(1.0 + c)) / c


@pytest.mark.parametrize("gamma", [1.0001, 1.01, 1.1, 1.5, 2.0, 10.0, 1e3])
@pytest.mark.parametrize("solver", SOLVERS)
def test_scalar_game_above_critical_gamma(solver, gamma):
    sol = solver(1.0, 1.0, 1.0, 1.0, 1.0, gamma)
    p = scalar_stabilizing_root(gamma)
    c = 1.0 - gamma**-2
    assert p > 0
    np.testing.assert_allclose(sol.P[0, 0], p, rtol=1e-9)
    np.testing.assert_allclose(sol.K[0, 0], p, rtol=1e-9)
    np.testing.assert_allclose(sol.L[0, 0], p / gamma**2, rtol=1e-9)
    np.testing.assert_allclose(sol.A_cl[0, 0], -np.sqrt(1.0 + c), rtol=1e-9)


@pytest.mark.parametrize("gamma", [0.1, 0.5, 0.569, 0.6, 0.664, 0.7, 0.71, 0.8, 0.9, 0.99, 0.9999, 1.0])
@pytest.mark.parametrize("solver", SOLVERS)
def test_scalar_game_below_critical_gamma_raises(solver, gamma):
    with pytest.raises(RiccatiError, match=r"gamma\*.*increase gamma"):
        solver(1.0, 1.0, 1.0, 1.0, 1.0, gamma)


def test_scalar_game_threshold_is_analytic():
    """Verify gamma* = 1 for A=B=D=Q=R=1 analytically, and that bisection finds it.

    The GARE is (1 - gamma^-2) p^2 - 2p - 1 = 0, Hamiltonian eigenvalues
    +-sqrt(2 - gamma^-2):
    * gamma < 1/sqrt2: imaginary Hamiltonian eigenvalues, no stabilizing solution;
    * 1/sqrt2 < gamma < 1: the stabilizing root is negative (not PSD);
    * gamma = 1: the equation is linear, p = -1/2, closed loop A = 1 unstable;
    * gamma > 1: the stabilizing root is positive -> gamma* = 1.
    """
    for gamma in [0.3, 0.6, 0.7]:
        ev = np.linalg.eigvals(hamiltonian_matrix(1, 1, 1, 1, 1, gamma))
        np.testing.assert_allclose(np.abs(ev.real), 0, atol=1e-12)
        np.testing.assert_allclose(np.sort(np.abs(ev.imag)), np.sqrt(gamma**-2 - 2), rtol=1e-12)
    for gamma in [0.72, 0.8, 0.95]:
        assert scalar_stabilizing_root(gamma) < 0
        ev = np.linalg.eigvals(hamiltonian_matrix(1, 1, 1, 1, 1, gamma))
        np.testing.assert_allclose(np.sort(ev.real), [-np.sqrt(2 - gamma**-2), np.sqrt(2 - gamma**-2)], rtol=1e-12)
    for gamma in [1.001, 2.0]:
        assert scalar_stabilizing_root(gamma) > 0
    gstar = critical_gamma(1.0, 1.0, 1.0, 1.0, 1.0, rel=1e-7)
    assert abs(gstar - 1.0) < 1e-6


def test_decoupled_two_state_game_below_gamma_star():
    # two copies of the scalar game: scipy may return the negative definite
    # stabilizing solution without raising; solve_gare must raise.
    I2 = np.eye(2)
    with pytest.raises(RiccatiError, match="not positive semidefinite"):
        solve_gare(I2, I2, I2, I2, I2, 0.8)
    sol = solve_gare(I2, I2, I2, I2, I2, 1.5)
    np.testing.assert_allclose(sol.P, scalar_stabilizing_root(1.5) * I2, rtol=1e-10)


# ------------------------------------------- every check fires on bad output
def _patch_are(monkeypatch, result):
    def fake(*args, **kwargs):
        if isinstance(result, Exception):
            raise result
        return np.array(result, dtype=float)

    monkeypatch.setattr(sla, "solve_continuous_are", fake)


@pytest.mark.parametrize(
    "fake,match",
    [
        ([[np.nan]], "non-finite"),
        ([[1e16]], "residual"),
        ([[1.0 + np.sqrt(2) + 1e-3]], "residual"),
        ([[1.0 - np.sqrt(2)]], "not positive semidefinite"),  # anti-stabilizing root, residual 0
    ],
)
def test_bad_scipy_output_is_rejected(monkeypatch, fake, match):
    _patch_are(monkeypatch, fake)
    with pytest.raises(RiccatiError, match=match):
        solve_gare(1.0, 1.0, 1.0, 1.0)


def test_non_symmetric_output_is_rejected(monkeypatch):
    _patch_are(monkeypatch, [[1.0, 0.5], [0.0, 1.0]])
    with pytest.raises(RiccatiError, match="non-symmetric"):
        solve_gare(np.eye(2), np.eye(2), np.eye(2), np.eye(2))


def test_non_stabilizing_psd_output_is_rejected(monkeypatch):
    # A = 1, Q = 0: p = 0 solves 2p - p^2 = 0 exactly and is PSD, but A - BK = 1.
    _patch_are(monkeypatch, [[0.0]])
    with pytest.raises(RiccatiError, match="not stabilizing"):
        solve_gare(1.0, 1.0, 0.0, 1.0)
    monkeypatch.undo()
    np.testing.assert_allclose(solve_gare(1.0, 1.0, 0.0, 1.0).P, [[2.0]], rtol=1e-12)


@pytest.mark.parametrize("exc", [np.linalg.LinAlgError("boom"), ValueError("bad")])
def test_scipy_exceptions_become_riccati_errors(monkeypatch, exc):
    _patch_are(monkeypatch, exc)
    with pytest.raises(RiccatiError, match="solve_continuous_are failed") as info:
        solve_gare(1.0, 1.0, 1.0, 1.0)
    assert info.value.__cause__ is exc


def test_care_imaginary_axis_unobservable_mode_message():
    # A = 0, Q = 0: p = 0 is the only solution and A - BK = 0 is not Hurwitz.
    for solver in SOLVERS:
        with pytest.raises(RiccatiError, match="imaginary axis"):
            solver(0.0, 1.0, 0.0, 1.0)


# ------------------------------------------------------------ validation
def test_input_validation_errors():
    A, B, Q, R, D = random_system(3, 3, 2)
    with pytest.raises(ShapeError, match="square"):
        solve_gare(np.ones((3, 2)), B, Q, R)
    with pytest.raises(ShapeError, match="B must have shape 3x"):
        solve_gare(A, np.ones((2, 2)), Q, R)
    with pytest.raises(ShapeError, match="2-D"):
        solve_gare(A, np.ones(3), Q, R)
    with pytest.raises(ShapeError, match="R must be 2x2"):
        solve_gare(A, B, Q, np.eye(3))
    with pytest.raises(ShapeError, match="Q must be 3x3"):
        solve_gare(A, B, np.eye(2), R)
    with pytest.raises(ShapeError, match="D must have shape 3x"):
        solve_gare(A, B, Q, R, np.ones((2, 1)), 5.0)
    for name, idx in [("A", 0), ("B", 1), ("Q", 2), ("R", 3)]:
        args = [A.copy(), B.copy(), Q.copy(), R.copy()]
        args[idx][0, 0] = np.nan
        with pytest.raises(NotFiniteError, match=f"{name} contains NaN"):
            solve_gare(*args)
    Dn = D.copy()
    Dn[1, 0] = np.inf
    with pytest.raises(NotFiniteError, match="D contains NaN or infinity at index"):
        solve_gare(A, B, Q, R, Dn, 5.0)
    with pytest.raises(NotPositiveDefiniteError, match="R must be positive definite"):
        solve_gare(A, B, Q, np.diag([1.0, -1.0]))
    with pytest.raises(NotPositiveDefiniteError, match="R must be symmetric"):
        solve_gare(A, B, Q, np.array([[1.0, 0.5], [0.0, 1.0]]))
    with pytest.raises(NotPositiveDefiniteError, match="Q must be positive semidefinite"):
        solve_gare(A, B, -np.eye(3), R)
    with pytest.raises(NotPositiveDefiniteError, match="gamma must be > 0"):
        solve_gare(A, B, Q, R, D, 0.0)
    with pytest.raises(NotPositiveDefiniteError, match="gamma must be > 0"):
        solve_gare(A, B, Q, R, D, -2.0)
    for bad in (np.nan, np.inf):
        with pytest.raises(NotFiniteError, match="gamma must be a finite"):
            solve_gare(A, B, Q, R, D, bad)
    with pytest.raises(RiccatiError, match="without gamma"):
        solve_gare(A, B, Q, R, D)
    with pytest.raises(RiccatiError, match="without a disturbance matrix D"):
        solve_gare(A, B, Q, R, gamma=3.0)
    with pytest.raises(ShapeError, match="complex"):
        solve_gare(A + 1j, B, Q, R)


@pytest.mark.parametrize("solver", SOLVERS)
def test_unstabilizable_pair_names_the_mode(solver):
    A = np.diag([2.0, -1.0])
    B = np.array([[0.0], [1.0]])
    with pytest.raises(NotStabilizableError, match=r"lambda = 2 .*w' B != 0"):
        solver(A, B, np.eye(2), np.eye(1))
    # imaginary-axis uncontrollable mode (oscillator not driven by B)
    A2 = sla.block_diag([[0.0, 1.0], [-1.0, 0.0]], [[-1.0]])
    B2 = np.array([[0.0], [0.0], [1.0]])
    with pytest.raises(NotStabilizableError, match=r"lambda = 0\+1j|lambda = 0-1j"):
        solver(A2, B2, np.eye(3), np.eye(1))
    # also with a disturbance: stabilizability concerns (A, B) only
    with pytest.raises(NotStabilizableError):
        solver(A, B, np.eye(2), np.eye(1), np.eye(2), 10.0)


def test_solution_is_immutable():
    sol = solve_gare(*random_system(4, 3, 1)[:4])
    with pytest.raises(dataclasses.FrozenInstanceError):
        sol.P = np.eye(3)  # type: ignore[misc]
    with pytest.raises(ValueError):
        sol.P[0, 0] = 1.0
    # the inputs are not aliased
    A, B, Q, R, _ = random_system(4, 3, 1)
    Q0 = Q.copy()
    solve_gare(A, B, Q, R)
    assert np.array_equal(Q, Q0)


def test_gare_residual_detects_perturbation():
    A, B, Q, R, D = random_system(5, 4, 2)
    sol = solve_gare(A, B, Q, R, D, 3 * critical_gamma(A, B, Q, R, D, rel=1e-3))
    assert gare_residual(A, B, Q, R, sol.P, D, sol.gamma) <= 1e-12
    assert gare_residual(A, B, Q, R, sol.P * (1 + 1e-3), D, sol.gamma) > 1e-5


# --------------------------------------------------------------- Kleinman
@pytest.mark.parametrize("seed,n,m", CASES)
def test_kleinman_care_converges_monotonically(seed, n, m):
    A, B, Q, R, _ = random_system(seed, n, m)
    ref = solve_gare(A, B, Q, R)
    K0 = solve_gare(A, B, 10.0 * np.eye(n), 0.1 * R).K  # stabilizing but not optimal
    res = kleinman(A, B, Q, R, K0)
    assert rel_diff(res.P, ref.P) <= 1e-9
    assert rel_diff(res.K, ref.K) <= 1e-9
    assert res.L is None
    assert res.iterations == len(res.iterates) == len(res.history) + 1
    assert res.iterations < 20
    assert res.solution.method == "kleinman" and res.solution.residual <= 1e-9
    # Kleinman (1968): P_0 >= P_1 >= ... >= P
    for Pk, Pk1 in zip(res.iterates, res.iterates[1:]):
        assert np.linalg.eigvalsh(Pk - Pk1)[0] >= -1e-9 * np.linalg.norm(Pk)
    for Pk in res.iterates:
        assert np.linalg.eigvalsh(Pk - ref.P)[0] >= -1e-9 * np.linalg.norm(Pk)


def test_kleinman_from_zero_gain_on_hurwitz_plant():
    A = np.array([[-1.0, 2.0], [0.0, -3.0]])
    B = np.array([[0.0], [1.0]])
    res = kleinman(A, B, np.eye(2), np.eye(1), np.zeros((1, 2)))
    np.testing.assert_allclose(res.P, solve_gare(A, B, np.eye(2), np.eye(1)).P, rtol=1e-10)


@pytest.mark.parametrize("seed,n,m", CASES[1:])
def test_kleinman_game_converges_to_gare(seed, n, m):
    A, B, Q, R, D = random_system(100 + seed, n, m, q=2)
    gamma = 2.0 * critical_gamma(A, B, Q, R, D, rel=1e-4)
    ref = solve_gare(A, B, Q, R, D, gamma)
    K0 = solve_gare(A, B, Q, R).K
    res = kleinman(A, B, Q, R, K0, D, gamma)
    assert rel_diff(res.P, ref.P) <= 1e-9
    assert rel_diff(res.L, ref.L) <= 1e-9
    assert res.solution.is_game


def test_kleinman_scalar_game_analytic():
    res = kleinman(1.0, 1.0, 1.0, 1.0, [[3.0]], 1.0, 2.0)
    np.testing.assert_allclose(res.P[0, 0], scalar_stabilizing_root(2.0), rtol=1e-12)


def test_kleinman_rejects_non_stabilizing_k0():
    A, B, Q, R, D = random_system(2, 3, 1)
    A = A + 5 * np.eye(3)  # make the plant unstable
    with pytest.raises(NotStabilizingError, match="does not stabilize"):
        kleinman(A, B, Q, R, np.zeros((1, 3)))
    with pytest.raises(NotStabilizingError, match="A - B K0 \\+ D L0"):
        kleinman(A, B, Q, R, np.zeros((1, 3)), D, 10.0)


def test_kleinman_errors():
    A, B, Q, R, D = random_system(6, 3, 2)
    K0 = solve_gare(A, B, 10 * np.eye(3), R).K
    with pytest.raises(ConvergenceError, match="not converged after 1 iterations"):
        kleinman(A, B, Q, R, K0, max_iter=1)
    with pytest.raises(ConvergenceError, match="not converged"):
        kleinman(A, B, Q, R, K0, tol=0.0, max_iter=3)
    with pytest.raises(ShapeError, match="K0 must have shape 2x3"):
        kleinman(A, B, Q, R, K0.T)
    with pytest.raises(NotFiniteError):
        kleinman(A, B, Q, R, np.full((2, 3), np.nan))
    with pytest.raises(ShapeError, match="L0 was given without D"):
        kleinman(A, B, Q, R, K0, L0=np.zeros((1, 3)))


def test_kleinman_game_below_gamma_star_raises():
    # scalar game with gamma* = 1: gamma = 0.9 has only a negative stabilizing root
    with pytest.raises((RiccatiError, ConvergenceError), match="gamma"):
        kleinman(1.0, 1.0, 1.0, 1.0, [[3.0]], 1.0, 0.9)
    with pytest.raises((RiccatiError, ConvergenceError), match="gamma"):
        kleinman(1.0, 1.0, 1.0, 1.0, [[3.0]], 1.0, 0.5)
