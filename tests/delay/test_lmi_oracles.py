"""delay.lmi against closed forms and an eigenvalue check written here (issue 13).

Scalar oracle.  For x' = a x + b int_{-tau}^0 x(t+s) ds the corrected LMI is
F = [[2 p a + tau s, p b], [p b, -s / tau]] < 0, p, s > 0.  It is homogeneous in (p, s); with p = 1
it holds iff 2a + tau s < 0 and (-2a - tau s) s / tau > b^2, whose best s = -a / tau gives
a^2 / tau^2 > b^2: feasible exactly for tau < |a| / |b| when a < 0, never when a >= 0.
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest

from uavgames.delay import lmi
from uavgames.delay.lmi import lmi_corrected, lmi_corrected_tau_max, lmi_seed
from uavgames.errors import DelayError, NotFiniteError, ParameterError, ShapeError

A_, B_ = -1.0, -0.5  # tau* = |a| / |b| = 2
TAU_STAR = 2.0


def _margin(P, S, F):
    """min over the LMI's constraints of the distance to violation (eigenvalues, numpy)."""
    return min(np.linalg.eigvalsh(P).min(), np.linalg.eigvalsh(S).min(), -np.linalg.eigvalsh((F + F.T) / 2).max())


def _F(A0, A1, tau, P, S):
    if tau == 0:
        return P @ A0 + A0.T @ P
    return np.block([[P @ A0 + A0.T @ P + tau * S, P @ A1], [A1.T @ P, -S / tau]])


@pytest.mark.parametrize("tau", [0.5, 1.5, 1.9])
def test_scalar_lmi_is_feasible_below_the_closed_form_bound(tau):
    r = lmi_corrected([[A_]], [[B_]], tau)
    assert r.feasible and r.verified and r.status == "optimal"
    assert r.tau == tau and r.beta is None and r.form == "corrected (Jensen)"
    F = _F(np.array([[A_]]), np.array([[B_]]), tau, r.P, r.S)
    # the strict inequalities are posed as >= I / <= -I: the solution keeps (close to) that distance
    assert _margin(r.P, r.S, F) > 0.999
    assert r.min_margin == pytest.approx(_margin(r.P, r.S, F), rel=1e-9)


@pytest.mark.parametrize("tau", [2.1, 3.0])
def test_scalar_lmi_is_infeasible_above_the_closed_form_bound(tau):
    r = lmi_corrected([[A_]], [[B_]], tau)
    assert not r.feasible
    assert r.status in ("infeasible", "infeasible_inaccurate")


def test_the_sign_of_the_delayed_gain_does_not_matter():
    # only b^2 enters: b = +0.5 has the same bound 2 (a mutant with p b on one side only would not)
    assert lmi_corrected([[A_]], [[0.5]], 1.9).feasible
    assert not lmi_corrected([[A_]], [[0.5]], 2.1).feasible


def test_a_2x2_system_is_verified_by_its_own_eigenvalues():
    # a block-diagonal pair of scalar systems: feasible iff both are, bound min(1/0.5, 2/0.5) = 2
    A0, A1 = np.diag([-1.0, -2.0]), np.array([[-0.5, 0.0], [0.0, 0.5]])
    r = lmi_corrected(A0, A1, 1.5)
    assert r.feasible and r.P.shape == (2, 2) and r.S.shape == (2, 2)
    F = _F(A0, A1, 1.5, r.P, r.S)
    assert r.min_margin == pytest.approx(_margin(r.P, r.S, F), rel=1e-9) and r.min_margin > 0.999
    assert not lmi_corrected(A0, A1, 2.2).feasible


@pytest.mark.parametrize("A0, feasible", [
    (np.array([[0.0, 1.0], [-2.0, -3.0]]), True),    # eigenvalues -1, -2
    (np.array([[0.0, 1.0], [2.0, -1.0]]), False),    # eigenvalues 1, -2
])
def test_at_zero_delay_it_is_the_lyapunov_lmi(A0, feasible):
    r = lmi_corrected(A0, 5.0 * np.eye(2), 0.0)  # A1 does not enter at tau = 0
    assert r.feasible is feasible and r.tau == 0.0
    if feasible:
        assert r.min_margin == pytest.approx(_margin(r.P, r.S, _F(A0, None, 0.0, r.P, r.S)), rel=1e-9)
        assert r.min_margin > 0.999


def test_a_solver_answer_that_fails_the_eigenvalue_check_is_not_feasible(monkeypatch):
    # "optimal" with an S that is not positive definite: the re-check must refuse it
    monkeypatch.setattr(lmi, "_solve_lmi", lambda build, n: ("optimal", np.eye(n), -np.eye(n)))
    r = lmi_corrected([[A_]], [[B_]], 1.0)
    bad = _margin(np.eye(1), -np.eye(1), _F(np.array([[A_]]), np.array([[B_]]), 1.0, np.eye(1), -np.eye(1)))
    assert not r.feasible and not r.verified and r.min_margin == pytest.approx(bad, rel=1e-12) and bad < -1
    # p = 1, s = 1/2 at tau = 1: F = [[-1.5, -0.5], [-0.5, -0.5]], eigenvalues -1 +- 1/sqrt(2) < 0
    P, S = np.eye(1), np.full((1, 1), 0.5)
    monkeypatch.setattr(lmi, "_solve_lmi", lambda build, n: ("optimal", P, S))
    r = lmi_corrected([[A_]], [[B_]], 1.0)
    assert r.feasible and r.verified
    assert r.min_margin == pytest.approx(_margin(P, S, _F(np.array([[A_]]), np.array([[B_]]), 1.0, P, S)), rel=1e-12)
    # a verified answer with a status other than optimal is not feasible either
    monkeypatch.setattr(lmi, "_solve_lmi", lambda build, n: ("infeasible", P, S))
    assert not lmi_corrected([[A_]], [[B_]], 1.0).feasible
    monkeypatch.setattr(lmi, "_solve_lmi", lambda build, n: ("optimal_inaccurate", P, S))
    assert lmi_corrected([[A_]], [[B_]], 1.0).feasible
    monkeypatch.setattr(lmi, "_solve_lmi", lambda build, n: ("infeasible", None, None))
    r = lmi_corrected([[A_]], [[B_]], 1.0)
    assert not r.feasible and not r.verified and r.min_margin is None


def test_the_seed_lmi_re_check_uses_every_block(monkeypatch):
    # beta S on the diagonal: with S = I, beta = 1 the (1,1) block is +I, so the margin is <= -1
    monkeypatch.setattr(lmi, "_solve_lmi", lambda build, n: ("optimal", np.eye(n), np.eye(n)))
    r = lmi_seed(-np.eye(2), 1.0)
    J = -np.eye(2)
    F2 = np.block([[np.eye(2), -np.eye(2)], [-np.eye(2), -np.eye(2)]])
    want = min(1.0, 1.0, -np.linalg.eigvalsh(2 * J).max(), -np.linalg.eigvalsh(F2).max())
    assert not r.feasible and not r.verified and r.min_margin == pytest.approx(want, rel=1e-12)
    assert r.beta == 1.0 and r.tau is None and r.form == "seed (2.57)"


def test_tau_max_bisects_to_the_closed_form_bound():
    t = lmi_corrected_tau_max([[A_]], [[B_]], 3.0, rtol=1e-2)
    assert TAU_STAR * (1 - 1.5e-2) <= t <= TAU_STAR


_LO1 = 0.5 * (3e-6 + 3.0)  # the first midpoint of [1e-6 tau_hi, tau_hi] = [3e-6, 3]


@pytest.mark.parametrize("max_iter, want", [
    (1, _LO1),                                  # mid 1.5 feasible -> lo
    (2, _LO1),                                  # mid 2.25 infeasible -> hi
    (3, 0.5 * (_LO1 + 0.5 * (_LO1 + 3.0))),     # mid 1.875 feasible -> lo
])
def test_tau_max_takes_max_iter_bisection_steps(max_iter, want):
    assert lmi_corrected_tau_max([[A_]], [[B_]], 3.0, rtol=1e-6, max_iter=max_iter) == pytest.approx(want, rel=1e-12)


def test_tau_max_stops_once_the_bracket_is_narrow():
    # rtol = 0.4: brackets [3e-6, 3] -> [1.5, 3] (width 1.5 > 1.2) -> [1.5, 2.25] (0.75 <= 0.9): stop at 1.5
    assert lmi_corrected_tau_max([[A_]], [[B_]], 3.0, rtol=0.4) == pytest.approx(0.5 * (3e-6 + 3.0), rel=1e-12)


def test_tau_max_ends_of_the_range():
    assert lmi_corrected_tau_max([[A_]], [[B_]], 1.0) == 1.0       # feasible at tau_hi
    assert lmi_corrected_tau_max([[0.5]], [[B_]], 1.0) == 0.0      # a > 0: infeasible at every delay


@pytest.mark.parametrize("kw, err", [
    ({"tau_hi": 0.0}, DelayError), ({"tau_hi": -1.0}, DelayError), ({"rtol": 0.0}, ParameterError),
    ({"rtol": 1.0}, ParameterError), ({"rtol": float("nan")}, ParameterError), ({"max_iter": 0}, ParameterError),
    ({"max_iter": 2.5}, ParameterError), ({"max_iter": True}, ParameterError),
])
def test_tau_max_rejects_bad_settings_before_solving(kw, err, monkeypatch):
    monkeypatch.setattr(lmi, "_solve_lmi", lambda build, n: pytest.fail("solved despite a bad setting"))
    args = {"tau_hi": 3.0, **kw}
    with pytest.raises(err):
        lmi_corrected_tau_max([[A_]], [[B_]], args.pop("tau_hi"), **args)


def test_bad_matrices_are_named():
    with pytest.raises(ShapeError, match="A1"):
        lmi_corrected(np.eye(2), np.eye(3), 0.5)
    with pytest.raises(ShapeError, match="J"):
        lmi_seed(np.ones((2, 3)))


def test_to_dict_is_the_public_fields():
    r = lmi_corrected([[A_]], [[B_]], 0.5)
    assert r.to_dict() == {"feasible": True, "status": "optimal", "form": "corrected (Jensen)", "tau": 0.5,
                           "beta": None, "verified": True, "note": r.note}
    assert "[0, tau]" in r.note


# --- the LMI as posed: each constraint X >> Y is cvxpy's PSD(X - Y); evaluated at given P, S -------------

def _posed(monkeypatch, fn, *args):
    """The constraints ``fn`` hands to the solver, evaluated at a fixed symmetric P, S (parameters)."""
    seen = {}

    def fake(build, n):
        seen["build"], seen["n"] = build, n
        return "infeasible", None, None

    monkeypatch.setattr(lmi, "_solve_lmi", fake)
    fn(*args)
    n = seen["n"]
    rng = np.random.default_rng(3)
    P0, S0 = (lambda M: M + M.T)(rng.normal(size=(n, n))), (lambda M: M + M.T)(rng.normal(size=(n, n)))
    P = cp.Parameter((n, n), symmetric=True, value=P0)
    S = cp.Parameter((n, n), symmetric=True, value=S0)
    cons = seen["build"](P, S)
    assert all(isinstance(c, cp.constraints.PSD) for c in cons)
    return P0, S0, [np.asarray(c.expr.value) for c in cons]


def _sym(M):
    return (M + M.T) / 2


J2 = np.array([[-1.0, 0.7], [0.2, -2.0]])  # not symmetric, so every transpose matters


def test_the_seed_lmi_posed_is_2_57(monkeypatch):
    P0, S0, got = _posed(monkeypatch, lmi_seed, J2, 0.8)
    I1, I2 = np.eye(2), np.eye(4)
    F2 = np.block([[0.8 * S0, P0 @ J2], [J2.T @ P0, -0.8 * S0]])
    want = [P0 - I1, S0 - I1, -I1 - _sym(P0 @ J2 + J2.T @ P0), -I2 - _sym(F2)]
    assert len(got) == 4
    for g, w in zip(got, want):
        np.testing.assert_allclose(g, w, rtol=0, atol=1e-12)


def test_the_seed_lmi_default_beta_is_one(monkeypatch):
    P0, S0, got = _posed(monkeypatch, lmi_seed, J2)
    F2 = np.block([[S0, P0 @ J2], [J2.T @ P0, -S0]])
    np.testing.assert_allclose(got[3], -np.eye(4) - _sym(F2), rtol=0, atol=1e-12)


@pytest.mark.parametrize("tau", [0.0, 0.7])
def test_the_corrected_lmi_posed_is_jensens(monkeypatch, tau):
    A1 = np.array([[0.3, -0.4], [0.5, 0.1]])
    P0, S0, got = _posed(monkeypatch, lmi_corrected, J2, A1, tau)
    I1 = np.eye(2)
    if tau == 0:
        want = [P0 - I1, S0 - I1, -I1 - _sym(P0 @ J2 + J2.T @ P0)]
    else:
        F = np.block([[P0 @ J2 + J2.T @ P0 + tau * S0, P0 @ A1], [A1.T @ P0, -S0 / tau]])
        want = [P0 - I1, S0 - I1, -np.eye(4) - _sym(F)]
    assert len(got) == len(want)
    for g, w in zip(got, want):
        np.testing.assert_allclose(g, w, rtol=0, atol=1e-12)


def test_the_solution_is_the_minimum_trace_one():
    # P = S = I meets every constraint here (F(I, I) <= -I by its eigenvalues), and trace P + trace S >= 2n
    # under P, S >= I: so the minimum-trace solution is P = S = I
    A0, A1, tau = np.array([[-1.0, 0.3], [0.2, -2.0]]), np.array([[-0.5, 0.1], [0.0, 0.5]]), 0.5
    assert np.linalg.eigvalsh(_sym(_F(A0, A1, tau, np.eye(2), np.eye(2)))).max() <= -1
    r = lmi_corrected(A0, A1, tau)
    np.testing.assert_allclose(r.P, np.eye(2), atol=1e-6)
    np.testing.assert_allclose(r.S, np.eye(2), atol=1e-6)
    assert np.array_equal(r.P, r.P.T) and np.array_equal(r.S, r.S.T)  # P = P', S = S' exactly


def test_an_infeasible_lmi_returns_no_matrices():
    r = lmi_corrected([[A_]], [[B_]], 3.0)
    assert r.P is None and r.S is None and r.min_margin is None and not r.verified


@pytest.mark.parametrize("call, name", [
    (lambda: lmi_seed(np.ones((2, 3))), "J"), (lambda: lmi_seed(-np.eye(2), "x"), "beta"),
    (lambda: lmi_seed(-np.eye(2), np.nan), "beta"), (lambda: lmi_corrected(np.ones((2, 3)), np.eye(2), 0.5), "A0"),
])
def test_bad_arguments_are_named_first(call, name):
    with pytest.raises((ShapeError, NotFiniteError)) as e:
        call()
    assert str(e.value).startswith(name + " ")


# --- the eigenvalue re-check term by term, on forced solver answers ------------------------------------

def _force(monkeypatch, status, P, S):
    monkeypatch.setattr(lmi, "_solve_lmi", lambda build, n: (status, P, S))


_A1F = np.array([[-0.5, 0.1], [0.0, 0.5]])
_RECHECK = [  # (A0, P, S): P's, S's and F's term binds, in that order (checked below)
    (np.array([[-10.0, 0.3], [0.2, -12.0]]), np.diag([0.2, 3.0]), np.diag([2.0, 2.0])),
    (np.array([[-10.0, 0.3], [0.2, -12.0]]), np.diag([3.0, 3.0]), np.diag([0.1, 2.0])),
    (np.array([[-1.0, 0.3], [0.2, -2.0]]), np.diag([3.0, 3.0]), np.diag([6.0, 6.0])),
]


@pytest.mark.parametrize("A0, P, S", _RECHECK)
def test_the_corrected_re_check_takes_the_smallest_of_its_three_terms(monkeypatch, A0, P, S):
    _force(monkeypatch, "optimal", P, S)
    r = lmi_corrected(A0, _A1F, 0.5)
    assert r.min_margin == pytest.approx(_margin(P, S, _F(A0, _A1F, 0.5, P, S)), rel=1e-12)
    assert r.P is P and r.S is S and r.status == "optimal"


def test_the_re_check_terms_each_bind_in_one_case():
    # the three cases above really exercise different terms (a check of the cases, not of lmi)
    binding = []
    for A0, P, S in _RECHECK:
        terms = [np.linalg.eigvalsh(P).min(), np.linalg.eigvalsh(S).min(),
                 -np.linalg.eigvalsh(_sym(_F(A0, _A1F, 0.5, P, S))).max()]
        binding.append(int(np.argmin(terms)))
    assert binding == [0, 1, 2]


def test_a_zero_margin_is_not_verified(monkeypatch):
    # tau = 0, P = diag(0, 1): P's eigenvalue 0 and P A0 + A0'P = diag(0, -4) give a margin of exactly 0,
    # and strictness needs > 0
    A0, A1 = np.array([[-1.0, 0.0], [0.0, -2.0]]), np.zeros((2, 2))
    _force(monkeypatch, "optimal", np.diag([0.0, 1.0]), np.eye(2))
    r = lmi_corrected(A0, A1, 0.0)
    assert r.min_margin == 0.0 and r.verified is False and r.feasible is False


@pytest.mark.parametrize("P, S", [(np.eye(1), None), (None, np.eye(1))])
def test_a_half_answer_is_not_checked(monkeypatch, P, S):
    _force(monkeypatch, "optimal", P, S)
    r = lmi_corrected([[A_]], [[B_]], 1.0)
    assert r.verified is False and r.feasible is False and r.min_margin is None
    _force(monkeypatch, "optimal", P, S)
    r = lmi_seed([[A_]])
    assert r.verified is False and r.feasible is False and r.min_margin is None


# F2's term is negative for every P, S > 0 (its (1,1) block beta S): P's, S's and F1's terms can only bind for a
# P or S that is not positive definite, or an unstable J
_SEED_RECHECK = [  # (P, S, J) with beta = 0.1: P's, S's, F1's term binds, in that order (checked below)
    (np.diag([-5.0, 1.0]), np.eye(2), -0.01 * np.eye(2)),
    (np.eye(2), np.diag([-5.0, 1.0]), -0.01 * np.eye(2)),
    (np.eye(2), np.eye(2), np.diag([1.0, -1.0])),
]


def _seed_terms(P, S, J, beta=0.1):
    F2 = np.block([[beta * S, P @ J], [J.T @ P, -beta * S]])
    return [np.linalg.eigvalsh(P).min(), np.linalg.eigvalsh(S).min(), -np.linalg.eigvalsh(P @ J + J.T @ P).max(),
            -np.linalg.eigvalsh(_sym(F2)).max()]


@pytest.mark.parametrize("P, S, J", _SEED_RECHECK)
def test_the_seed_re_check_takes_the_smallest_of_its_four_terms(monkeypatch, P, S, J):
    _force(monkeypatch, "optimal", P, S)
    r = lmi_seed(J, 0.1)
    assert r.min_margin == pytest.approx(min(_seed_terms(P, S, J)), rel=1e-12)
    assert r.P is P and r.S is S and r.status == "optimal" and r.feasible is False and r.verified is False
    assert r.note.startswith("never feasible: the diagonal blocks beta S and -beta S")


def test_the_seed_re_check_terms_each_bind_in_one_case():
    assert [int(np.argmin(_seed_terms(P, S, J))) for P, S, J in _SEED_RECHECK] == [0, 1, 2]


def test_the_seed_lmi_with_beta_zero_and_j_zero_has_margin_zero_not_feasible(monkeypatch):
    # beta = 0, J = 0: every block of F1 and F2 is 0, so the margin is exactly 0: not strict
    _force(monkeypatch, "optimal", np.eye(2), np.eye(2))
    r = lmi_seed(np.zeros((2, 2)), 0.0)
    assert r.min_margin == 0.0 and r.verified is False and r.feasible is False


def test_the_solver_is_clarabel(monkeypatch):
    # the module promises Clarabel (interior point; cvxpy's default here is the first-order SCS)
    seen = []
    real = cp.Problem.solve

    def spy(self, *a, **kw):
        seen.append(kw.get("solver"))
        return real(self, *a, **kw)

    monkeypatch.setattr(cp.Problem, "solve", spy)
    lmi_corrected([[A_]], [[B_]], 0.5)
    lmi_seed([[A_]])
    assert seen == [cp.CLARABEL, cp.CLARABEL]


def test_notes_and_names(monkeypatch):
    r = lmi_corrected([[A_]], [[B_]], 0.5)
    assert r.note.startswith("feasible => asymptotically stable for every delay in [0, tau]")
    with pytest.raises(DelayError) as e:
        lmi_corrected_tau_max([[A_]], [[B_]], -1.0)
    assert str(e.value).startswith("tau_hi ")
