"""Algorithms 1-2 step by step against a hand-written iteration (SciPy's Lyapunov solver), their stopping
and failure paths, and the gamma* hint (mutation survivors of hinf/designs, docs/mutation.md)."""

import functools
import math
import re

import numpy as np
import pytest
import scipy.linalg as sla

from uavgames.errors import ConvergenceError, NotStabilizingError, RiccatiError, ShapeError
from uavgames.hinf.designs import _gamma_message, alg1, alg2, nash, suboptimal
from uavgames.hinf.gamma_star import gamma_star_gare
from uavgames.hinf.plant import make_plant
from uavgames.linalg import solve_gare

from .conftest import random_plant as _random_plant

random_plant = functools.lru_cache(maxsize=None)(_random_plant)  # plants are frozen; gamma* bisection is slow


@functools.lru_cache(maxsize=None)
def _gstar(seed):
    pl = random_plant(seed)
    return gamma_star_gare(pl.A, pl.B, pl.Q, pl.R, pl.D, rtol=1e-6)[1]


def _lyap(Ak, Qk):
    """Independent: SciPy's Bartels-Stewart for Ak' P + P Ak + Qk = 0."""
    P = sla.solve_continuous_lyapunov(Ak.T, -Qk)
    return 0.5 * (P + P.T)


def _hand_iteration(pl, kind, tol, max_iter=200):
    """(4.33)-(4.37) written out: the iterate k uses (F_(k-1), P_(k-1)); stop when F and P both settle."""
    A, B, D, Q, R, g = pl.A, pl.B, pl.D, pl.Q, pl.R, pl.gamma
    F = np.array(pl.F0)
    P_prev = None
    out = []
    for k in range(1, max_iter + 1):
        N = np.zeros((pl.p, pl.n)) if P_prev is None else D.T @ P_prev / g**2
        Qk = Q + F.T @ R @ F
        if kind == "seed":
            Ak = A - B @ F + 0.5 * D @ N
        elif kind == "newton":
            Ak = A - B @ F + D @ N
            Qk = Qk - g**2 * N.T @ N
        else:  # alg2
            Ak = A - B @ F
            if P_prev is not None:
                Qk = Qk + P_prev @ D @ D.T @ P_prev / g**2
        P = _lyap(Ak, Qk)
        F_new = np.linalg.solve(R, B.T @ P)
        step = np.linalg.norm(F_new - F)
        P_step = math.inf if P_prev is None else np.linalg.norm(P - P_prev)
        out.append((k, F_new, P, step, P_step))
        if step <= tol * max(1.0, np.linalg.norm(F_new)) and P_step <= tol * max(1.0, np.linalg.norm(P)):
            break
        F, P_prev = F_new, P
    return out


def _plant(seed=3):
    pl = random_plant(seed)
    return pl.with_(X0=np.diag([1.0, 2.0, 3.0, 4.0]))  # so that tr(P X0) != tr(P)


@pytest.mark.parametrize("kind", ["seed", "newton", "alg2"])
def test_every_iterate_and_its_record_follow_the_hand_iteration(kind):
    pl = _plant()
    tol = 1e-12
    d = alg2(pl) if kind == "alg2" else alg1(pl, variant=kind)
    hand = _hand_iteration(pl, kind, tol)
    assert d.method == ("alg2" if kind == "alg2" else "alg1")
    assert d.iterations == len(d.history) == len(hand)
    assert d.converged is True and d.feedback == "y"
    want_extras = {"gare_residual"} | ({"variant"} if kind != "alg2" else set())
    assert set(d.extras) == want_extras
    if kind != "alg2":
        assert d.extras["variant"] == kind
    for rec, (k, F, P, step, P_step) in zip(d.history, hand):
        sc = max(1.0, np.abs(F).max())
        assert rec.k == k
        np.testing.assert_allclose(rec.F, F, rtol=0, atol=1e-8 * sc)
        np.testing.assert_allclose(rec.K, F @ pl.Cplus, rtol=0, atol=1e-8 * sc)
        G = pl.D.T @ P / pl.gamma**2
        np.testing.assert_allclose(rec.N, G @ pl.Cplus, rtol=0, atol=1e-8 * max(1.0, np.abs(G).max()))
        assert rec.cost == pytest.approx(np.trace(P @ pl.X0), rel=1e-8)
        assert rec.cost != pytest.approx(np.trace(P), rel=1e-3)
        assert set(rec.extra) == {"P_step"}
        if math.isinf(P_step):
            assert k == 1 and math.isinf(rec.extra["P_step"])
        else:
            assert rec.extra["P_step"] == pytest.approx(P_step, rel=1e-5, abs=1e-9 * np.linalg.norm(P))
        assert rec.step == pytest.approx(step, rel=1e-5, abs=1e-9 * sc)
    # the limit: the stabilizing GARE solution, its gains and its residual
    P_are = sla.solve_continuous_are(pl.A, np.hstack([pl.B, pl.D]), pl.Q,
                                     sla.block_diag(pl.R, -pl.gamma**2 * np.eye(pl.p)))
    assert np.linalg.norm(d.P - P_are) <= 1e-8 * np.linalg.norm(P_are)
    assert 0 <= d.extras["gare_residual"] <= 1e-9


def test_first_iterate_of_every_algorithm_is_the_value_of_F0():
    """N_0 = 0 and P_0 = 0: iterate 1 is the Lyapunov equation of F0 alone in all three."""
    pl = _plant()
    P1 = _lyap(pl.A - pl.B @ pl.F0, pl.Q + pl.F0.T @ pl.R @ pl.F0)
    for d in (alg1(pl), alg1(pl, variant="newton"), alg2(pl)):
        assert d.history[0].cost == pytest.approx(np.trace(P1 @ pl.X0), rel=1e-10)
        np.testing.assert_allclose(d.history[0].F, np.linalg.solve(pl.R, pl.B.T @ P1), rtol=1e-9, atol=1e-10)


def test_default_F0_is_the_lqr_gain_of_Q_I():
    pl = _plant().with_(F0=None)
    K_lqr = np.linalg.solve(pl.R, pl.B.T @ sla.solve_continuous_are(pl.A, pl.B, np.eye(pl.n), pl.R))
    P1 = _lyap(pl.A - pl.B @ K_lqr, pl.Q + K_lqr.T @ pl.R @ K_lqr)
    for d in (alg1(pl), alg2(pl)):
        assert d.history[0].cost == pytest.approx(np.trace(P1 @ pl.X0), rel=1e-9)


@pytest.mark.parametrize("fn,who", [(alg2, "alg2"), (lambda p, F0=None, **kw: alg1(p, F0, **kw), "alg1 (seed)"),
                                    (lambda p, F0=None, **kw: alg1(p, F0, variant="newton", **kw), "alg1 (newton)")])
def test_an_exhausted_budget_names_the_algorithm_and_its_last_gain_step(fn, who):
    pl = _plant()
    F1 = _hand_iteration(pl, "alg2", 0.0, max_iter=1)[0][1]  # iterate 1 is the same in all three
    step = np.linalg.norm(F1 - pl.F0)
    msg = (f"{who}: not converged after 1 iterations (last ||F_k - F_(k-1)||_F = {step:.3g}); "
           "increase max_iter or gamma, or start from a better F0.")
    with pytest.raises(ConvergenceError) as e:
        fn(pl, max_iter=1)
    assert str(e.value) == msg


def test_default_budget_is_200_iterations():
    """random_plant(0) at 1.05 gamma*: both converge too slowly for 200 iterations (and reach it)."""
    pl = random_plant(0)
    hi = _gstar(0)
    slow = pl.with_(gamma=1.05 * hi)
    for fn in (alg1, alg2):
        with pytest.raises(ConvergenceError, match=r"not converged after 200 iterations"):
            fn(slow)


def test_the_last_gains_of_an_exhausted_budget_are_not_checked():
    """alg1 (newton) on random_plant(0) at 1.2 gamma*: F_1 gives an unstable A_2 (iterate 2 raises RiccatiError);
    with max_iter = 1 the exhausted budget is what is reported."""
    pl = random_plant(0)
    hi = _gstar(0)
    p2 = pl.with_(gamma=1.2 * hi)
    (k, F1, P1, _, _), = _hand_iteration(p2, "newton", 0.0, max_iter=1)
    A2 = p2.A - p2.B @ F1 + p2.D @ (p2.D.T @ P1 / p2.gamma**2)
    alpha = np.max(np.linalg.eigvals(A2).real)
    assert alpha > 0
    with pytest.raises(RiccatiError) as e:
        alg1(p2, variant="newton")
    # above gamma*: no gamma* hint, the advice instead
    assert str(e.value) == (f"alg1 (newton): iterate 2 lost closed-loop stability (spectral abscissa of A_k = "
                            f"{alpha:.6g}). Start from a better F0 (e.g. the LQR gain).")
    with pytest.raises(ConvergenceError, match=r"^alg1 \(newton\): not converged after 1 iterations"):
        alg1(p2, variant="newton", max_iter=1)


def test_non_stabilizing_F0_message():
    pl = random_plant(0)
    alpha = np.max(np.linalg.eigvals(pl.A).real)
    for fn, who in ((alg2, "alg2"), (alg1, "alg1 (seed)")):
        with pytest.raises(NotStabilizingError) as e:
            fn(pl, np.zeros((pl.m, pl.n)))
        assert str(e.value) == (
            f"{who}: the initial gain F0 does not stabilize the plant: A - B F0 has an eigenvalue with real part "
            f"{alpha:.6g} >= 0. Pass a stabilizing F0 (m x n), e.g. an LQR gain, or omit F0 so that the "
            "model-based method computes one.")


def test_F0_of_the_wrong_shape_is_named():
    pl = random_plant(0)
    for fn in (alg1, alg2):
        for bad in (np.zeros((pl.m, pl.n + 1)), np.zeros((pl.n, pl.m + 1)), np.zeros(pl.n)):
            with pytest.raises(ShapeError, match=r"\bF0\b"):
                fn(pl, bad)


def test_diverging_lyapunov_equation_names_gamma_star(monkeypatch):
    """Below gamma* alg2 fails with a RiccatiError that names gamma*.  random_plant(2) at gamma*/2 fails by
    losing closed-loop stability or by a singular Lyapunov equation, which one first depends on rounding
    (iterate 19 or 23 with different numpy/scipy builds), so the Lyapunov branch is forced: the third
    Lyapunov solve raises."""
    import uavgames.hinf.designs as designs
    from uavgames.errors import LyapunovError

    pl = random_plant(2)
    hi = _gstar(2)
    low = pl.with_(gamma=0.5 * hi)
    with pytest.raises(RiccatiError) as e:
        alg2(low)
    assert str(e.value).startswith("alg2: iterate") or str(e.value).startswith("alg2: the iterates diverge")
    assert f"gamma* = {hi:.6g}" in str(e.value)

    real, calls = designs.solve_lyapunov, []

    def third_fails(A, Q):
        calls.append(A)
        if len(calls) == 3:
            raise LyapunovError("singular")
        return real(A, Q)

    monkeypatch.setattr(designs, "solve_lyapunov", third_fails)
    with pytest.raises(RiccatiError) as e:
        alg2(low)
    assert str(e.value).startswith("alg2: the iterates diverge (the Lyapunov equation of iterate 3 failed).")
    assert f"gamma* = {hi:.6g}" in str(e.value)
    calls.clear()  # above gamma* there is no gamma hint: the solver's own error is passed on
    with pytest.raises(ConvergenceError, match=r"^alg2: the Lyapunov equation of iterate 3 failed: singular$"):
        alg2(pl)


def test_a_loose_tolerance_stops_before_the_gare_and_is_rejected():
    pl = _plant()
    hand = _hand_iteration(pl, "alg2", 1e-3)
    assert len(hand) > 1
    from uavgames.linalg import gare_residual

    res = gare_residual(pl.A, pl.B, pl.Q, pl.R, hand[-1][2], pl.D, pl.gamma)
    assert 1e-9 < res < 1.0
    with pytest.raises(RiccatiError, match=r"^alg2: converged to a P that is not the stabilizing PSD GARE solution "
                                           r"\(GARE residual "):
        alg2(pl, tol=1e-3)


def test_a_singular_P_is_accepted():
    """A stable state that neither Q nor the other states see: P = blkdiag(P1, 0) is PSD and singular."""
    pl = random_plant(1, n=3)
    n = pl.n + 1
    A = sla.block_diag(pl.A, [[-1.0]])
    B = np.vstack([pl.B, np.zeros((1, pl.m))])
    D = np.vstack([pl.D, np.zeros((1, pl.p))])
    C = np.hstack([pl.C, np.zeros((pl.q, 1))])
    C[0, -1] = 1.0
    Q = sla.block_diag(pl.Q, [[0.0]])
    F0 = np.hstack([pl.F0, np.zeros((pl.m, 1))])
    big = make_plant(A, B, C, D, Q, pl.R, pl.gamma, F0=F0)
    for d in (alg1(big), alg2(big)):
        assert abs(d.P[-1]).max() <= 1e-12 * np.abs(d.P).max()
        assert np.linalg.norm(d.P[:-1, :-1] - nash(pl).P) <= 1e-8 * np.linalg.norm(d.P)
    assert n == 4


def test_gamma_message_above_and_at_gamma_star():
    pl = random_plant(3)
    assert _gamma_message(pl) == ""  # 1.5 gamma*
    hi = _gstar(3)
    at = pl.with_(gamma=hi)
    msg = _gamma_message(at)
    assert msg == (f" gamma = {hi:.6g} is at or below the critical attenuation level gamma* = {hi:.6g} "
                   f"(the smallest gamma with a stabilizing PSD solution of the GARE 4.14); pass gamma > {hi:.6g}.")


def test_suboptimal_gamma_hint_uses_the_Q_of_4_10():
    """gamma above the GARE's gamma* (Q) but below that of (4.10) (Q + L'R^-1 L): the hint names the latter."""
    pl = random_plant(3)
    L = 5.0 * np.eye(pl.m, pl.n)
    QL = pl.Q + L.T @ np.linalg.solve(pl.R, L)
    hq = _gstar(3)
    _, hl = gamma_star_gare(pl.A, pl.B, QL, pl.R, pl.D, rtol=1e-6)
    assert hl > 1.2 * hq
    mid = pl.with_(gamma=0.5 * (hq + hl))
    with pytest.raises(RiccatiError) as e:
        suboptimal(mid, L)
    assert f"gamma* = {hl:.6g}" in str(e.value)
    nash(mid)  # the GARE itself is feasible there


def test_no_gamma_star_no_hint():
    """A marginal mode that Q does not see: no gamma gives a stabilizing GARE solution (gamma_star_gare raises),
    and nash's error is solve_gare's, with nothing appended."""
    pl = make_plant([[0.0]], [[1.0]], [[1.0]], [[1.0]], [[0.0]], [[1.0]], 5.0)
    with pytest.raises(RiccatiError) as e0:
        solve_gare(pl.A, pl.B, pl.Q, pl.R, pl.D, pl.gamma)
    with pytest.raises(RiccatiError):
        gamma_star_gare(pl.A, pl.B, pl.Q, pl.R, pl.D, rtol=1e-6)
    with pytest.raises(RiccatiError) as e:
        nash(pl)
    assert str(e.value) == str(e0.value)
    assert not re.search("XX", str(e.value))


def test_suboptimal_L_of_the_wrong_shape_is_named():
    pl = random_plant(3)
    for bad in (np.zeros((pl.m, pl.n + 1)), np.zeros((pl.n, pl.n)), np.zeros(pl.n)):
        with pytest.raises(ShapeError, match=r"\bL\b"):
            suboptimal(pl, bad)
