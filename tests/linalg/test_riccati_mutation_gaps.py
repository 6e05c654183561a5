"""Mutation gaps of uavgames.linalg.riccati (issue 13): the verification rules of a raw solver output at their
boundaries (asymmetry, residual, PSD and Hurwitz tolerances), the Hamiltonian solver's imaginary-axis count and
its scale ``max(1, ||H||_2)``, the residual's denominator, and the error messages and hints word for word.

Most cases are diagonal or scalar problems solved by hand; a raw output is fed to the checks by replacing
SciPy's ARE solver (as tests/linalg/test_riccati.py does)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import scipy.linalg as sla

import uavgames.linalg.riccati as riccati
from uavgames.errors import NotStabilizableError, RiccatiError, ShapeError
from uavgames.linalg import gare_residual, kleinman, solve_gare, solve_gare_hamiltonian


def _patch_are(monkeypatch, result):
    def fake(a, b, q, r, *args, **kw):
        if isinstance(result, Exception):
            raise result
        return np.array(result, dtype=float)

    monkeypatch.setattr(sla, "solve_continuous_are", fake)


GENERIC = " Check that (Q, A) is detectable and that A, B, Q, R are well scaled."


def _game_hint(gamma: str) -> str:
    return (f" gamma = {gamma} may be below the critical attenuation level gamma* (no stabilizing positive "
            "semidefinite solution exists there); increase gamma.")


# -------------------------------------------------------------------------------- messages
def test_unstabilizable_message_lists_every_mode():
    A = np.diag([2.0, 3.0, -1.0])
    B = np.array([[0.0], [0.0], [1.0]])
    with pytest.raises(NotStabilizableError) as exc:
        solve_gare(A, B, np.eye(3), 1.0)
    assert str(exc.value).startswith(
        "(A, B) is not stabilizable: the unstable/imaginary-axis mode(s) lambda = 2 (left eigenvector w = "
        "[1. 0. 0.]); lambda = 3 (left eigenvector w = [0. 1. 0.]) cannot be influenced by B")


def test_non_finite_output_message_names_solver_equation_and_hint(monkeypatch):
    _patch_are(monkeypatch, [[np.nan]])
    with pytest.raises(RiccatiError) as exc:
        solve_gare(1.0, 1.0, 1.0, 1.0)
    assert str(exc.value) == "solve_gare: the solver returned a non-finite P for the Riccati equation (CARE)." + GENERIC
    with pytest.raises(RiccatiError) as exc:
        solve_gare(1.0, 1.0, 1.0, 1.0, 1.0, 2.0)
    assert str(exc.value) == ("solve_gare: the solver returned a non-finite P for the game Riccati equation."
                              + _game_hint("2"))


def test_imaginary_axis_hint_lists_every_unobservable_axis_mode(monkeypatch):
    _patch_are(monkeypatch, np.full((2, 2), np.nan))
    # A = [[0, 1], [-1, 0]] (+-j), Q = 0: both modes are unobservable and on the axis
    with pytest.raises(RiccatiError) as exc:
        solve_gare([[0.0, 1.0], [-1.0, 0.0]], np.eye(2), np.zeros((2, 2)), np.eye(2))
    msg = str(exc.value)
    hint = msg[msg.index(" (Q, A)"):]
    assert hint.startswith(" (Q, A) has unobservable mode(s) on the imaginary axis: lambda = 0+1j (eigenvector [")
    assert hint.count("lambda = ") == 2 and "]); lambda = 0-1j (eigenvector [" in hint
    assert hint.endswith("]); make Q weight that mode (e.g. add a small multiple of the identity to Q).")


def _hint_for_mode(monkeypatch, A):
    """Hint for a failed CARE whose first state (the mode of A[:k, :k]) is not weighted by Q."""
    n = A.shape[0]
    _patch_are(monkeypatch, np.full((n, n), np.nan))
    Q = np.zeros((n, n))
    Q[-1, -1] = 1.0
    with pytest.raises(RiccatiError) as exc:
        solve_gare(A, np.eye(n), Q, np.eye(n))
    return str(exc.value)


@pytest.mark.parametrize("lam", [1e-8, 1e-8 * 0.999])
def test_axis_test_of_the_hint_includes_its_bound(monkeypatch, lam):
    # |Re lambda| <= 1e-8 max(1, |lambda|) counts as on the axis: lambda = 1e-8 exactly and just below
    msg = _hint_for_mode(monkeypatch, np.diag([lam, -1.0]))
    assert "(Q, A) has unobservable mode(s) on the imaginary axis: lambda = 1e-08" in msg or \
        "(Q, A) has unobservable mode(s) on the imaginary axis: lambda = 9.99e-09" in msg


@pytest.mark.parametrize("lam", [1.5e-8, 0.5, -1e-9])
def test_modes_off_the_axis_get_the_generic_hint(monkeypatch, lam):
    # 1.5e-8 > 1e-8 max(1, 1.5e-8); 0.5 is unstable, not on the axis; -1e-9 < -1e-10 is a stable mode, which
    # the unobservable-mode search of the hint skips (only_unstable)
    msg = _hint_for_mode(monkeypatch, np.diag([lam, -1.0]))
    assert msg.endswith(GENERIC)


def test_axis_test_of_the_hint_scales_with_the_modulus(monkeypatch):
    # lambda = 1e-8 +- 5j: |Re| = 1e-8 <= 1e-8 * 5 -> on the axis
    A = sla.block_diag([[1e-8, 5.0], [-5.0, 1e-8]], [[-1.0]])
    msg = _hint_for_mode(monkeypatch, A)
    assert "(Q, A) has unobservable mode(s) on the imaginary axis: lambda = 1e-08+5j" in msg


def test_not_stabilizing_messages(monkeypatch):
    # CARE a = b = r = 1, q = 0: p = 0 solves 2p - p^2 = 0 and is PSD, but A - BK = 1
    _patch_are(monkeypatch, [[0.0]])
    with pytest.raises(RiccatiError) as exc:
        solve_gare(1.0, 1.0, 0.0, 1.0)
    assert str(exc.value) == ("solve_gare: the solution of the Riccati equation (CARE) is not stabilizing: A - B K "
                              "has an eigenvalue with real part 1 >= 0." + GENERIC)
    # game, same data, d = 1, gamma = 2: p = 0 solves 2p - p^2 + p^2 / 4 = 0, A - BK + DL = 1
    with pytest.raises(RiccatiError) as exc:
        solve_gare(1.0, 1.0, 0.0, 1.0, 1.0, 2.0)
    assert str(exc.value) == ("solve_gare: the solution of the game Riccati equation is not stabilizing: "
                              "A - B K + D L has an eigenvalue with real part 1 >= 0." + _game_hint("2"))


def test_hamiltonian_and_kleinman_name_themselves():
    # scalar game a = b = d = q = r = 1: gamma* = 1; for 1/sqrt 2 < gamma < 1 the stable subspace gives P < 0
    with pytest.raises(RiccatiError, match=r"^solve_gare_hamiltonian: the solution of the game Riccati equation is "
                                           r"not positive semidefinite \(smallest eigenvalue "):
        solve_gare_hamiltonian(1.0, 1.0, 1.0, 1.0, 1.0, 0.9)
    # kleinman from K0 = 2 with tol = 0.1 stops at p_0 = 2.5 (relative residual 0.25 / 12.25)
    with pytest.raises(RiccatiError, match=r"^kleinman: the solution of the Riccati equation \(CARE\) has relative "
                                           r"residual 0\.0204 > rtol = 1e-09, so the solver's answer is wrong\. Check"):
        kleinman(1.0, 1.0, 1.0, 1.0, [[2.0]], tol=0.1)


def test_scipy_failure_messages():
    # a huge gamma makes SciPy's stacked weight blkdiag(R, -gamma^2 I) singular
    with pytest.raises(RiccatiError) as exc:
        solve_gare(1.0, 1.0, 1.0, 1.0, 1.0, 1e60)
    assert str(exc.value) == (
        "solve_gare: scipy.linalg.solve_continuous_are failed (Matrix r is numerically singular.). gamma = 1e+60 is "
        "so large that the stacked weight blkdiag(R, -gamma^2 I) is numerically singular: pass a smaller gamma, or "
        "drop D and gamma for the plain CARE (the limit gamma -> inf).")


@pytest.mark.parametrize("text", ["Matrix r is numerically singular.", "r is odd", "boom"])
def test_scipy_failure_of_the_care_gets_the_care_hint(monkeypatch, text):
    _patch_are(monkeypatch, ValueError(text))
    with pytest.raises(RiccatiError) as exc:
        solve_gare(1.0, 1.0, 1.0, 1.0)
    assert str(exc.value) == f"solve_gare: scipy.linalg.solve_continuous_are failed ({text})." + GENERIC


def test_scipy_failure_of_the_game_without_singular_r_gets_the_gamma_hint(monkeypatch):
    for text in ("Matrix r is ill-conditioned.", "Matrix R is numerically singular.", "singular"):
        _patch_are(monkeypatch, np.linalg.LinAlgError(text))
        with pytest.raises(RiccatiError) as exc:
            solve_gare(1.0, 1.0, 1.0, 1.0, 1.0, 2.0)
        assert str(exc.value) == f"solve_gare: scipy.linalg.solve_continuous_are failed ({text})." + _game_hint("2")


def test_gare_residual_checks_P():
    with pytest.raises(ShapeError, match=r"^P must be 2x2 to match the state dimension but is 3x3"):
        gare_residual(-np.eye(2), np.eye(2), np.eye(2), np.eye(2), np.eye(3))


def test_no_deprecation_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        np.testing.assert_allclose(solve_gare(0.0, 1.0, 1.0, 1.0).P, [[1.0]], rtol=1e-12)
        np.testing.assert_allclose(solve_gare_hamiltonian(0.0, 1.0, 1.0, 1.0).P, [[1.0]], rtol=1e-12)


# ----------------------------------------------------------------------------- the residual
def test_gare_residual_by_its_definition():
    # a = 2, b = 1, r = 4, q = 3, d = 1, gamma = 0.5, p = 1: PA = 2, PBR^-1B'P = 0.25, gamma^-2 PDD'P = 4
    num = abs(2 + 2 - 0.25 + 4 + 3)
    den = 2 + 2 + 0.25 + 4 + 3
    assert gare_residual(2.0, 1.0, 3.0, 4.0, 1.0, 1.0, 0.5) == pytest.approx(num / den, rel=1e-14)
    assert gare_residual(2.0, 1.0, 3.0, 4.0, 1.0) == pytest.approx(abs(4 - 0.25 + 3) / (4 + 0.25 + 3), rel=1e-14)


# ------------------------------------------------------------------ boundaries of the checks
def test_small_relative_asymmetry_of_a_large_solution_is_accepted(monkeypatch):
    # a = 0, b = r = 1, Q = 1e12 I: P = 1e6 I; an off-diagonal 1e-4 is 7e-11 of ||P|| (< 1e-8)
    _patch_are(monkeypatch, [[1e6, 1e-4], [0.0, 1e6]])
    sol = solve_gare(np.zeros((2, 2)), np.eye(2), 1e12 * np.eye(2), np.eye(2))
    np.testing.assert_allclose(sol.P, 1e6 * np.eye(2), rtol=0, atol=1e-4)


def test_asymmetry_rule_is_strict(monkeypatch):
    # with the asymmetry tolerance 0, an exactly symmetric P (asymmetry 0) still passes
    monkeypatch.setattr(riccati, "_ASYM_RTOL", 0.0)
    _patch_are(monkeypatch, [[1.0, 0.0], [0.0, 1.0]])
    np.testing.assert_array_equal(solve_gare(np.zeros((2, 2)), np.eye(2), np.eye(2), np.eye(2)).P, np.eye(2))


def test_exact_solution_passes_rtol_zero(monkeypatch):
    # a = 0, b = q = r = 1: p = 1, residual 0 - 1 + 1 = 0 exactly
    _patch_are(monkeypatch, [[1.0]])
    assert solve_gare(0.0, 1.0, 1.0, 1.0, rtol=0.0).P[0, 0] == 1.0


def test_psd_tolerance_is_relative_to_max_1_norm_P(monkeypatch):
    # A = -I, B = R = I, Q = diag(q, 0): P = diag(-1 + sqrt(1 + q), 0); perturb the zero eigenvalue
    A, B = -np.eye(2), np.eye(2)
    # q = 1: ||P|| = 0.414 < 1, the bound is -1e-9: -1.5e-9 is rejected
    _patch_are(monkeypatch, np.diag([np.sqrt(2) - 1, -1.5e-9]))
    with pytest.raises(RiccatiError, match=r"not positive semidefinite \(smallest eigenvalue -1\.5e-09"):
        solve_gare(A, B, np.diag([1.0, 0.0]), np.eye(2), rtol=1e-6)
    # q = 99: ||P|| = 9, the bound is -9e-9: -5e-9 is accepted
    _patch_are(monkeypatch, np.diag([9.0, -5e-9]))
    sol = solve_gare(A, B, np.diag([99.0, 0.0]), np.eye(2), rtol=1e-6)
    assert sol.P[1, 1] == -5e-9


def test_psd_rule_is_strict(monkeypatch):
    # with the PSD tolerance 0, a singular PSD P (smallest eigenvalue exactly 0) still passes
    monkeypatch.setattr(riccati, "_PSD_RTOL", 0.0)
    _patch_are(monkeypatch, np.zeros((2, 2)))
    sol = solve_gare(-np.eye(2), np.eye(2), np.zeros((2, 2)), np.eye(2))
    np.testing.assert_array_equal(sol.P, np.zeros((2, 2)))


def test_an_eigenvalue_on_the_axis_is_not_stabilizing_even_without_margin(monkeypatch):
    monkeypatch.setattr(riccati, "_HURWITZ_RTOL", 0.0)
    _patch_are(monkeypatch, [[0.0]])
    with pytest.raises(RiccatiError, match="not stabilizing"):
        solve_gare(0.0, 1.0, 0.0, 1.0)


def _zero_solution(monkeypatch, diag):
    """Q = 0 and a Hurwitz diagonal A: P = 0 is the stabilizing solution and A_cl = A."""
    n = len(diag)
    _patch_are(monkeypatch, np.zeros((n, n)))
    return solve_gare(np.diag(diag), np.eye(n), np.zeros((n, n)), np.eye(n))


def test_hurwitz_margin_is_1e_12_max_1_norm2_A_cl(monkeypatch):
    # ||A_cl||_2 = 1: -1.5e-12 < -1e-12 is stabilizing
    assert _zero_solution(monkeypatch, [-1.5e-12, -1.0]).eigenvalues[-1].real == -1.5e-12
    # ||A_cl||_2 = 10: -5e-12 is not below -1e-11
    with pytest.raises(RiccatiError, match=r"not stabilizing: A - B K has an eigenvalue with real part -5e-12 >= 0"):
        _zero_solution(monkeypatch, [-5e-12, -10.0])
    # ||A_cl||_2 = 3 (the Frobenius norm is 6): -4e-12 < -3e-12 is stabilizing
    assert _zero_solution(monkeypatch, [-4e-12, -3.0, -3.0, -3.0, -3.0]).eigenvalues[-1].real == -4e-12


# ---------------------------------------------------------------- Hamiltonian imaginary axis
def test_hamiltonian_axis_tolerance_uses_max_1_norm2_H():
    # A = 0 (2 x 2), B = R = I, Q = 0.0144 I: H = [[0, -I], [-Q, 0]], ||H||_2 = 1 (||H||_F = 1.414),
    # eigenvalues +-0.12 (double): 0.12 > 0.1 * 1 -> solved, P = 0.12 I
    sol = solve_gare_hamiltonian(np.zeros((2, 2)), np.eye(2), 0.0144 * np.eye(2), np.eye(2), imag_tol=0.1)
    np.testing.assert_allclose(sol.P, 0.12 * np.eye(2), rtol=1e-12)
    # imag_tol = 0.2: all four count as on the axis, although the stable ones are in the open left half plane
    with pytest.raises(RiccatiError, match=r"^solve_gare_hamiltonian: the Hamiltonian matrix has 4 eigenvalue\(s\) "
                                           r"on the imaginary axis and 2 \(not 2\) in the open left half plane"):
        solve_gare_hamiltonian(np.zeros((2, 2)), np.eye(2), 0.0144 * np.eye(2), np.eye(2), imag_tol=0.2)


def test_hamiltonian_axis_tolerance_scales_with_a_norm_above_one():
    # a = 0, b = 1, r = 1/4, q = 0.01: H = [[0, -4], [-0.01, 0]], ||H||_2 = 4, eigenvalues +-0.2 <= 0.1 * 4
    with pytest.raises(RiccatiError, match=r"has 2 eigenvalue\(s\) on the imaginary axis"):
        solve_gare_hamiltonian(0.0, 1.0, 0.01, 0.25, imag_tol=0.1)
    # and 0.2 > 0.04 * 4: solved, -4 p^2 + 0.01 = 0 -> p = 0.05
    np.testing.assert_allclose(solve_gare_hamiltonian(0.0, 1.0, 0.01, 0.25, imag_tol=0.04).P, [[0.05]], rtol=1e-12)


def test_hamiltonian_axis_test_includes_its_bound():
    # a = 0, b = r = 1, q = 0.25: eigenvalues +-0.5 = imag_tol * max(1, ||H||_2 = 1)
    with pytest.raises(RiccatiError, match=r"has 2 eigenvalue\(s\) on the imaginary axis"):
        solve_gare_hamiltonian(0.0, 1.0, 0.25, 1.0, imag_tol=0.5)


# ------------------------------------------------------------------------ the remaining gaps
def test_the_first_malformed_argument_is_reported():
    # B has the wrong number of rows and Q the wrong size: B is checked first
    with pytest.raises(ShapeError, match=r"^B must have shape 3x\? but has shape 2x1"):
        solve_gare(-np.eye(3), np.ones((2, 1)), np.eye(2), 1.0)


def test_gamma_limit_is_exclusive():
    from uavgames.errors import ParameterError

    # gamma = 1e150 is accepted (its square 1e300 is finite) and reaches SciPy, whose stacked weight is singular
    with pytest.raises(RiccatiError, match=r"gamma = 1e\+150 is so large that the stacked weight"):
        solve_gare(1.0, 1.0, 1.0, 1.0, 1.0, 1e150)
    with pytest.raises(ParameterError, match=r"too large to square"):
        solve_gare(1.0, 1.0, 1.0, 1.0, 1.0, 1.0000001e150)


def test_gare_residual_with_a_denominator_below_one_is_still_relative():
    # a = b = 0.1, r = 1, q = 0.01, p = 0.1: PA = 0.01, PBR^-1B'P = 1e-4, residual 0.02 - 1e-4 + 0.01
    num = 0.02 - 1e-4 + 0.01
    den = 0.02 + 1e-4 + 0.01
    assert gare_residual(0.1, 0.1, 0.01, 1.0, 0.1) == pytest.approx(num / den, rel=1e-13)


def test_hamiltonian_answer_is_verified_with_rtol_1e_9_by_default(monkeypatch):
    # scale U2 by 1 + 1e-6: P = U2 U1^-1 is scaled too (still symmetric), its relative residual is ~1e-6
    real_schur = sla.schur

    def perturbed(H, **kw):
        T, Z, sdim = real_schur(H, **kw)
        n = H.shape[0] // 2
        Z = Z.copy()
        Z[n:, :n] *= 1 + 1e-6
        return T, Z, sdim

    monkeypatch.setattr(sla, "schur", perturbed)
    with pytest.raises(RiccatiError, match=r"^solve_gare_hamiltonian: the solution of the Riccati equation \(CARE\) "
                                           r"has relative residual .* > rtol = 1e-09"):
        solve_gare_hamiltonian(0.0, 1.0, 1.0, 1.0)
    sol = solve_gare_hamiltonian(0.0, 1.0, 1.0, 1.0, rtol=1e-5)
    assert sol.P[0, 0] == pytest.approx(1 + 1e-6, rel=1e-12)


@pytest.mark.parametrize("ratio,graph", [(999.5, False), (1000.5, True)])
def test_hamiltonian_subspace_is_a_graph_unless_cond_U1_exceeds_1_over_1000_eps(monkeypatch, ratio, graph):
    # replace U1 by diag(1, ratio * eps): singular (no graph [I; P]) iff ratio <= 1000
    real_schur = sla.schur

    def fake(H, **kw):
        T, Z, sdim = real_schur(H, **kw)
        Z = Z.copy()
        Z[:2, :2] = np.diag([1.0, ratio * np.finfo(float).eps])
        return T, Z, sdim

    monkeypatch.setattr(sla, "schur", fake)
    with pytest.raises(RiccatiError) as exc:
        solve_gare_hamiltonian(-np.eye(2), np.eye(2), np.eye(2), np.eye(2))
    assert ("is not a graph [I; P] (U1 is singular" in str(exc.value)) is not graph
