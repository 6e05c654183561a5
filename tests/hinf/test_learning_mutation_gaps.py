"""Algorithms 3-4: argument checks, result fields, the least squares of iteration 0 recomputed by hand,
the budgets and tolerances, and Algorithm 4's rank decisions (mutation survivors of hinf/learning,
docs/mutation.md)."""

import dataclasses
import functools

import numpy as np
import pytest
import scipy.linalg as sla

from uavgames.errors import (
    ConvergenceError,
    NotPersistentlyExcitingError,
    NotPositiveDefiniteError,
    NotStabilizingError,
    ShapeError,
)
from uavgames.hinf.learning import (
    OutputData,
    StateData,
    alg3,
    alg4,
    collect_data,
    min_data_groups,
    output_derivatives,
)
from uavgames.hinf.plant import f16_lateral
from uavgames.linalg import observability_matrix, solve_gare
from uavgames.models import f16_lateral as f16m

from .conftest import random_plant as _random_plant

random_plant = functools.lru_cache(maxsize=None)(_random_plant)


@pytest.fixture(scope="module")
def f16():
    return f16_lateral()


@pytest.fixture(scope="module")
def sdata(f16):
    return collect_data(f16, f16.F0, None, 0.1, 90, np.random.default_rng(0))


@pytest.fixture(scope="module")
def odata(f16):
    pl4 = f16.with_(Q=f16m.K_ALG4 * f16.C.T @ f16.C)
    return collect_data(pl4, f16.F0, None, 0.1, 90, np.random.default_rng(1), measure="output", guard=3)


def _scipy_game(pl, Q=None):
    """Independent: SciPy's ARE on the stacked indefinite form; returns P, F = R^-1 B'P, G = gamma^-2 D'P."""
    Q = pl.Q if Q is None else Q
    P = sla.solve_continuous_are(pl.A, np.hstack([pl.B, pl.D]), Q, sla.block_diag(pl.R, -pl.gamma**2 * np.eye(pl.p)))
    return P, np.linalg.solve(pl.R, pl.B.T @ P), pl.D.T @ P / pl.gamma**2


# --------------------------------------------------------------------------- Algorithm 3


def test_alg3_checks_and_names_every_argument(f16, sdata):
    Q, R, g, F0, C = f16.Q, f16.R, f16.gamma, f16.F0, f16.C
    cases = [
        (dict(Q=np.eye(5)), ShapeError, r"^Q must have shape 6x6"),
        (dict(Q=-np.eye(6)), NotPositiveDefiniteError, r"^Q must be positive semidefinite"),
        (dict(R=np.eye(3)), ShapeError, r"^R must have shape 2x2"),
        (dict(R=np.zeros((2, 2))), NotPositiveDefiniteError, r"^R must be positive definite"),
        (dict(gamma=-1.0), NotPositiveDefiniteError, r"^gamma must be > 0"),
        (dict(F0=np.zeros((2, 5))), ShapeError, r"^F0 must have shape 2x6"),
        (dict(F0=np.zeros((3, 6))), ShapeError, r"^F0 must have shape 2x6"),
        (dict(C=np.zeros((4, 5))), ShapeError, r"^C must have shape \?x6"),
        (dict(X0=np.eye(5)), ShapeError, r"^X0 must have shape 6x6"),
        (dict(X0=np.ones(6)), ShapeError, r"^X0 must be a 2-D matrix"),
    ]
    for change, exc, pattern in cases:
        kw = dict(Q=Q, R=R, gamma=g, F0=F0, C=C)
        kw.update(change)
        X0 = kw.pop("X0", None)
        with pytest.raises(exc, match=pattern):
            alg3(sdata, kw["Q"], kw["R"], kw["gamma"], kw["F0"], kw["C"], X0=X0)


def test_alg3_result_fields_against_the_game_solution(f16, sdata):
    P, F, G = _scipy_game(f16)
    X0 = np.diag(np.arange(1.0, 7.0))
    res = alg3(sdata, f16.Q, f16.R, f16.gamma, f16.F0, f16.C, X0=X0)
    assert res.method == "alg3" and res.converged is True
    assert res.iterations == len(res.history) >= 3
    assert [h.k for h in res.history] == list(range(res.iterations))
    assert np.linalg.norm(res.G - G) <= 1e-4 * np.linalg.norm(G)
    assert np.linalg.norm(res.N - G @ f16.Cplus) <= 1e-4 * np.linalg.norm(G @ f16.Cplus)
    assert np.linalg.norm(res.F - F) <= 1e-4 * np.linalg.norm(F)
    assert res.n_blocks == 1 and res.basis is None
    # the records: F_(k+1), K = F C+, N = G C+, cost tr(P_k X0) with the X0 given
    last = res.history[-1]
    np.testing.assert_allclose(last.F, res.F, rtol=0, atol=1e-12 * np.abs(res.F).max())
    np.testing.assert_allclose(last.K, res.F @ f16.Cplus, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(last.N, res.G @ f16.Cplus, rtol=1e-12, atol=1e-14)
    assert last.cost == pytest.approx(np.trace(P @ X0), rel=1e-4)
    assert abs(last.cost - np.trace(P)) > 1e-2 * np.trace(P)
    # the result's least-squares numbers are those of the last iteration
    assert set(last.extra) == {"ls_residual", "ls_condition"}
    assert res.ls_residual == last.extra["ls_residual"] and res.ls_condition == last.extra["ls_condition"]
    assert all(h.extra["ls_condition"] != res.ls_condition for h in res.history[:2])
    assert all(h.extra["ls_residual"] != res.ls_residual for h in res.history[:2])


def _hand_least_squares(data, Q, R, gamma, F, G):
    """(4.53)-(4.55) for the gains (F, G), integrals by the trapezoid rule on a 2x finer reading of Simpson: here
    Simpson's weights written out per interval (1 4 2 4 ... 4 1) dt / 3."""
    x, u, d = np.asarray(data.x), np.asarray(data.u), np.asarray(data.d)
    n, m, p = x.shape[1], u.shape[1], d.shape[1]
    w = np.full(data.steps + 1, 2.0)
    w[1::2] = 4.0
    w[0] = w[-1] = 1.0
    w *= data.dt / 3.0
    iu = np.triu_indices(n)
    rows, rhs = [], []
    Qbar = -F.T @ R @ F - Q - gamma**2 * G.T @ G
    for s in data.starts:
        seg = slice(s, s + data.steps + 1)
        X, U, D = x[seg], u[seg], d[seg]
        xa, xb = x[s], x[s + data.steps]
        dq = (np.outer(xb, xb) - np.outer(xa, xa))
        dq = (2 * dq - np.diag(np.diag(dq)))[iu]  # x'Px = svec(P)' (x x' with off-diagonals doubled)
        Izz = np.einsum("j,ja,jb->ab", w, X, X)
        Izd = np.einsum("j,ja,jb->ab", w, X, D)
        Izv = np.einsum("j,ja,jb->ab", w, X, U + X @ F.T)
        rows.append(np.concatenate([dq, -2 * gamma**2 * Izd.reshape(-1), -2 * (Izv @ R).reshape(-1)]))
        rhs.append(np.sum(Izz * Qbar))
    Phi, Psi = np.array(rows), np.array(rhs)
    sc = np.linalg.norm(Phi, axis=0)
    th = np.linalg.lstsq(Phi / sc, Psi, rcond=None)[0] / sc
    sv = np.linalg.svd(Phi / sc, compute_uv=False)
    resid = np.linalg.norm(Phi @ th - Psi) / np.linalg.norm(Psi)
    nP = len(iu[0])
    P = np.zeros((n, n))
    P[iu] = th[:nP]
    P = P + np.triu(P, 1).T
    return P, th[nP:nP + n * p].reshape(n, p).T, th[nP + n * p:].reshape(n, m).T, resid, sv[0] / sv[-1]


def test_alg3_iteration_0_is_the_hand_built_least_squares(f16, sdata):
    """The first record: F_1 and the residual / condition of (4.53) at (F0, G0 = 0), built here entry by entry."""
    res = alg3(sdata, f16.Q, f16.R, f16.gamma, f16.F0, f16.C)
    P0, G1, F1, resid, cond = _hand_least_squares(sdata, f16.Q, f16.R, f16.gamma, np.array(f16.F0), np.zeros((2, 6)))
    rec = res.history[0]
    assert rec.k == 0
    np.testing.assert_allclose(rec.F, F1, rtol=0, atol=1e-7 * np.abs(F1).max())
    np.testing.assert_allclose(rec.N, G1 @ f16.Cplus, rtol=0, atol=1e-7 * np.abs(G1).max())
    assert rec.cost == pytest.approx(np.trace(P0), rel=1e-9)
    assert rec.extra["ls_residual"] == pytest.approx(resid, rel=1e-3)
    assert rec.extra["ls_condition"] == pytest.approx(cond, rel=1e-6)
    # and P0 is the value of F0 (the Lyapunov equation), F1 = R^-1 B'P0, G1 = gamma^-2 D'P0
    Pl = sla.solve_continuous_lyapunov((f16.A - f16.B @ f16.F0).T, -(f16.Q + f16.F0.T @ f16.R @ f16.F0))
    assert np.linalg.norm(P0 - Pl) <= 1e-6 * np.linalg.norm(Pl)


def test_exactly_min_data_groups_groups_are_enough():
    pl = random_plant(3)
    nu = min_data_groups(pl.n, pl.m, pl.p)
    data = collect_data(pl, pl.F0, None, 0.1, nu, np.random.default_rng(3))
    res = alg3(data, pl.Q, pl.R, pl.gamma, pl.F0, pl.C)
    assert res.n_groups == res.n_unknowns == nu
    _, F, _ = _scipy_game(pl)
    assert np.linalg.norm(res.F - F) <= 1e-4 * np.linalg.norm(F)
    short = dataclasses.replace(data, starts=np.asarray(data.starts)[:-1])
    with pytest.raises(NotPersistentlyExcitingError, match=rf"^alg3: {nu - 1} data groups for {nu} unknowns"):
        alg3(short, pl.Q, pl.R, pl.gamma, pl.F0, pl.C)


def test_alg3_default_budget_is_50_and_the_message_names_the_step(f16, sdata):
    with pytest.raises(ConvergenceError, match=r"^alg3: not converged after 50 iterations \(last \|\|F_\(k\+1\) - "
                                               r"F_k\|\|_F = [0-9.e+-]+\); increase max_iter or gamma, or collect more "
                                               r"\(and richer\) data\.$"):
        alg3(sdata, f16.Q, f16.R, f16.gamma, f16.F0, f16.C, tol=-1.0)  # a negative tol never settles


def test_alg3_rejects_data_that_do_not_fit_the_bellman_equation():
    """The logged input differs from the applied one by 0.01 (sines): the relative residual is ~3e-4, between
    the default max_residual 1e-4 and 1."""
    pl = random_plant(3)
    data = collect_data(pl, pl.F0, None, 0.1, 2 * min_data_groups(pl.n, pl.m, pl.p), np.random.default_rng(0))
    t = data.dt * np.arange(np.shape(data.x)[0])
    bad = dataclasses.replace(data, u=np.asarray(data.u) + 0.01 * np.stack([np.sin(7 * t), np.cos(3 * t)], 1))
    loose = alg3(bad, pl.Q, pl.R, pl.gamma, pl.F0, pl.C, max_residual=1.0)
    assert 1e-4 < loose.history[0].extra["ls_residual"] < 1e-2
    with pytest.raises(NotPersistentlyExcitingError, match=r"^alg3: iteration 0: the data do not fit"):
        alg3(bad, pl.Q, pl.R, pl.gamma, pl.F0, pl.C)


# --------------------------------------------------------------------------- Algorithm 4


def test_alg4_works_with_guard_equal_to_the_default_half_width(f16, odata):
    k = f16m.K_ALG4
    _, F, _ = _scipy_game(f16, k * f16.C.T @ f16.C)
    res = alg4(odata, f16.R, f16.gamma, k, f16m.K0_SEED, 6)
    assert res.method == "alg4" and res.K is None and res.N is None
    Ob = observability_matrix(f16.A, f16.C)[: res.n_blocks * f16.q]
    assert np.linalg.norm(res.F @ Ob - F) <= 1e-4 * np.linalg.norm(F)
    with pytest.raises(ShapeError, match="guard samples"):
        alg4(odata, f16.R, f16.gamma, k, f16m.K0_SEED, 6, half_width=4)


def test_alg4_default_budget_is_50(f16, odata):
    with pytest.raises(ConvergenceError, match=r"^alg4: not converged after 50 iterations"):
        alg4(odata, f16.R, f16.gamma, f16m.K_ALG4, f16m.K0_SEED, 6, tol=-1.0)


def _rel_sv(M):
    sc = np.linalg.norm(M, axis=0)
    sc[sc == 0] = 1.0
    s = np.linalg.svd(M / sc, compute_uv=False)
    return s / s[0], s[0]


def test_alg4_rank_is_counted_relative_to_the_largest_singular_value(f16, odata):
    """rank = #{relative singular values of the column-scaled Y samples > rank_tol}; a rank_tol just above the 6th
    relative singular value gives rank 5 < 6 and the error lists the relative singular values."""
    h = 3
    idx = (np.asarray(odata.starts)[:, None] + np.arange(odata.steps + 1)[None, :]).ravel()
    Y = output_derivatives(np.asarray(odata.y), odata.dt, 2, h)
    rel, s0 = _rel_sv(Y[idx])
    assert s0 > 1.05  # correlated columns: the band (rel_6 / s0^2, rel_6] is not empty
    assert rel[5] > 1e-3 > 1e-8 > rel[6]
    tol = rel[5] * (1 + 1e-9)
    with pytest.raises(NotPersistentlyExcitingError) as e:
        alg4(odata, f16.R, f16.gamma, f16m.K_ALG4, f16m.K0_SEED, 6, n_blocks=2, rank_tol=tol)
    msg = str(e.value)
    assert msg.startswith("alg4: Y = [y; ...; y^(1)] spans only 5 < n = 6 dimensions")
    assert np.array2string(rel[:7], precision=2) in msg
    # just below: rank 6, learned
    alg4(odata, f16.R, f16.gamma, f16m.K_ALG4, f16m.K0_SEED, 6, n_blocks=2, rank_tol=rel[5] * (1 - 1e-6))


def test_alg4_an_output_that_is_identically_zero_changes_nothing(f16, odata):
    """A dead sensor (a zero column of y): its column scale is 0 (replaced by 1), the learned gain on the live
    outputs is the same and the gain on the dead one is 0."""
    y = np.asarray(odata.y)
    dead = OutputData(dt=odata.dt, steps=odata.steps, starts=odata.starts, y=np.hstack([y, np.zeros((len(y), 1))]),
                      u=odata.u, d=odata.d)
    K0 = np.hstack([f16m.K0_SEED, np.zeros((2, 1))])
    ref = alg4(odata, f16.R, f16.gamma, f16m.K_ALG4, f16m.K0_SEED, 6)
    res = alg4(dead, f16.R, f16.gamma, f16m.K_ALG4, K0, 6)
    q = y.shape[1]
    assert res.n_blocks == ref.n_blocks == 2
    live = [i for i in range(2 * (q + 1)) if i % (q + 1) != q]
    np.testing.assert_allclose(res.F[:, live], ref.F, rtol=0, atol=1e-8 * np.abs(ref.F).max())
    assert np.abs(res.F[:, [q, 2 * q + 1]]).max() <= 1e-12 * np.abs(ref.F).max()


def test_alg4_checks_and_names_its_arguments(f16, odata):
    cases = [
        (dict(R=np.eye(3)), ShapeError, r"^R must have shape 2x2"),
        (dict(R=-np.eye(2)), NotPositiveDefiniteError, r"^R must be positive definite"),
        (dict(gamma=0.0), NotPositiveDefiniteError, r"^gamma must be > 0"),
        (dict(k=-1.0), NotPositiveDefiniteError, r"^k must be > 0"),
        (dict(K0=np.zeros((2, 3))), ShapeError, r"^K0 must have shape 2x4"),
        (dict(K0=np.zeros((1, 4))), ShapeError, r"^K0 must have shape 2x4"),
    ]
    for change, exc, pattern in cases:
        kw = dict(R=f16.R, gamma=f16.gamma, k=f16m.K_ALG4, K0=f16m.K0_SEED)
        kw.update(change)
        with pytest.raises(exc, match=pattern):
            alg4(odata, kw["R"], kw["gamma"], kw["k"], kw["K0"], 6)
    with pytest.raises(TypeError, match="alg4 needs OutputData"):
        alg4(StateData(dt=odata.dt, steps=odata.steps, starts=odata.starts, x=odata.y, u=odata.u, d=odata.d),
             f16.R, f16.gamma, 1.0, f16m.K0_SEED, 6)


def test_solve_gare_is_the_same_game(f16):
    """The oracle of this file against the package's solver (two independent routes to the same P)."""
    P, F, _ = _scipy_game(f16)
    sol = solve_gare(f16.A, f16.B, f16.Q, f16.R, f16.D, f16.gamma)
    assert np.linalg.norm(np.asarray(sol.P) - P) <= 1e-9 * np.linalg.norm(P)


def _shift(data, front=0, back=0):
    """The same samples with ``front`` dropped at the start and ``back`` at the end (starts move with them)."""
    end = np.shape(data.y)[0] - back
    cut = slice(front, end)
    return OutputData(dt=data.dt, steps=data.steps, starts=np.asarray(data.starts) - front, y=np.asarray(data.y)[cut],
                      u=np.asarray(data.u)[cut], d=np.asarray(data.d)[cut])


def test_alg4_needs_half_width_guard_samples_at_both_ends(f16, odata):
    """odata has exactly 3 guard samples before the first group and after the last one."""
    assert np.asarray(odata.starts)[0] == 3
    assert np.asarray(odata.starts)[-1] + odata.steps + 3 == np.shape(odata.y)[0] - 1
    for cut in (dict(front=1), dict(back=1)):
        with pytest.raises(ShapeError, match=r"^alg4: the data need 3 guard samples"):
            alg4(_shift(odata, **cut), f16.R, f16.gamma, f16m.K_ALG4, f16m.K0_SEED, 6)
    # with half_width 2 one sample less on each side is enough
    res = alg4(_shift(odata, front=1, back=1), f16.R, f16.gamma, f16m.K_ALG4, f16m.K0_SEED, 6, half_width=2)
    assert res.n_blocks == 2


def test_alg4_uses_the_stencil_it_asks_guard_samples_for(f16):
    """guard = 1 and half_width = 1 (three-point central differences): the first group starts one sample in, so a
    wider stencil than the one checked would leave its first samples without y'."""
    pl4 = f16.with_(Q=f16m.K_ALG4 * f16.C.T @ f16.C)
    data = collect_data(pl4, f16.F0, None, 0.1, 90, np.random.default_rng(1), measure="output", guard=1)
    _, F, _ = _scipy_game(pl4)
    # its O(dt^2) error leaves a relative singular value ~1.5e-6 on the input terms: rank_tol 1e-5
    res = alg4(data, f16.R, f16.gamma, f16m.K_ALG4, f16m.K0_SEED, 6, half_width=1, rank_tol=1e-5)
    Ob = observability_matrix(f16.A, f16.C)[:8]
    assert res.n_blocks == 2
    assert np.linalg.norm(res.F @ Ob - F) <= 1e-3 * np.linalg.norm(F)


def test_alg4_with_full_state_output_needs_one_block():
    """C = I: y = x has rank n already, so nu = 1 (y' would contain B u: C B != 0)."""
    pl = random_plant(3).with_(C=np.eye(4))
    data = collect_data(pl, pl.F0, None, 0.1, 2 * min_data_groups(4, 2, 2), np.random.default_rng(3), measure="output")
    _, F, _ = _scipy_game(pl)
    for nb in (None, 1):
        res = alg4(data, pl.R, pl.gamma, 1.0, pl.F0, 4, n_blocks=nb)
        assert res.n_blocks == 1
        assert np.linalg.norm(res.F - F) <= 1e-4 * np.linalg.norm(F)
    with pytest.raises(ShapeError, match="n_blocks must be >= 1"):
        alg4(data, pl.R, pl.gamma, 1.0, pl.F0, 4, n_blocks=0)


def test_alg4_unobservable_data_stop_at_n_blocks():
    """y = x1 with x1' = -x1 never excited: Y = [y, y'] has rank 1 for every nu; the search stops at nu = n = 2."""
    from uavgames.hinf.plant import make_plant

    pl = make_plant(-np.eye(2), [[0.0], [1.0]], [[1.0, 0.0]], [[0.0], [1.0]], np.diag([1.0, 0.0]), [[1.0]], 5.0)
    data = collect_data(pl, np.zeros((1, 2)), None, 0.1, 10, np.random.default_rng(0), measure="output")
    with pytest.raises(NotPersistentlyExcitingError, match=r"^alg4: Y = \[y; \.\.\.; y\^\(1\)\] spans only 1 < n = 2 "):
        alg4(data, pl.R, pl.gamma, 1.0, np.zeros((1, 1)), 2)


def test_alg3_gain_steps_and_the_rcond_threshold(f16, sdata):
    """Each record's step is ||F_(k+1) - F_k||_F; rcond is the smallest admissible sigma_min / sigma_max of the
    column-scaled Phi (= 1 / its condition number), checked at every iteration."""
    res = alg3(sdata, f16.Q, f16.R, f16.gamma, f16.F0, f16.C)
    Fs = [np.asarray(f16.F0)] + [h.F for h in res.history]
    for k, h in enumerate(res.history):
        assert h.step == pytest.approx(np.linalg.norm(Fs[k + 1] - Fs[k]), rel=1e-9, abs=1e-12 * np.linalg.norm(res.F))
    conds = [h.extra["ls_condition"] for h in res.history]
    assert max(conds) > 1.2 * conds[0]
    with pytest.raises(NotPersistentlyExcitingError, match=r"^alg3: iteration 0: the least-squares matrix Phi"):
        alg3(sdata, f16.Q, f16.R, f16.gamma, f16.F0, f16.C, rcond=1.001 / conds[0])
    ok = alg3(sdata, f16.Q, f16.R, f16.gamma, f16.F0, f16.C, rcond=0.999 / max(conds))
    assert ok.iterations == res.iterations


def test_alg3_divergence_at_low_gamma_quotes_the_condition_of_iteration_0(f16, sdata):
    """gamma = 0.03 < gamma*: a later iterate makes Phi singular; the message compares it with iteration 0 (whose
    column-scaled condition number does not depend on gamma: gamma scales one block of columns)."""
    good = alg3(sdata, f16.Q, f16.R, f16.gamma, f16.F0, f16.C)
    cond0 = good.history[0].extra["ls_condition"]
    from uavgames.errors import RiccatiError

    with pytest.raises(RiccatiError) as e:
        alg3(sdata, f16.Q, f16.R, 0.03, f16.F0, f16.C, max_iter=200)
    msg = str(e.value)
    assert msg.startswith("alg3: iteration ") and "makes Phi singular" in msg
    assert f"exciting at iteration 0 (condition number {cond0:.3g})" in msg
    assert f"||F_0||_F = {np.linalg.norm(f16.F0):.3g}" in msg


def test_alg4_result_fields_in_output_coordinates(f16, odata):
    """F~, G~, P~ on Y = O x: F~ O = F, G~ O = G, O' P~ O = P of the game with Q = k C'C; U is an orthonormal
    basis of range(O); the records carry F~ (as F and K), G~ and the cost Y0' P~ Y0 of the first sample."""
    k = f16m.K_ALG4
    pl4 = f16.with_(Q=k * f16.C.T @ f16.C)
    P, F, G = _scipy_game(pl4)
    res = alg4(odata, f16.R, f16.gamma, k, f16m.K0_SEED, 6)
    Ob = observability_matrix(f16.A, f16.C)[:8]
    assert res.method == "alg4" and res.converged is True
    assert res.iterations == len(res.history) >= 3
    assert res.n_groups == 90 and res.n_unknowns == min_data_groups(6, 2, 2)
    assert np.linalg.norm(res.G @ Ob - G) <= 1e-4 * np.linalg.norm(G)
    assert np.linalg.norm(Ob.T @ res.P @ Ob - P) <= 1e-4 * np.linalg.norm(P)
    U = res.basis
    assert U.shape == (8, 6)
    np.testing.assert_allclose(U.T @ U, np.eye(6), atol=1e-12)
    assert np.linalg.norm(U @ (U.T @ Ob) - Ob) <= 1e-6 * np.linalg.norm(Ob)
    last = res.history[-1]
    np.testing.assert_allclose(last.F, res.F, rtol=0, atol=1e-12 * np.abs(res.F).max())
    np.testing.assert_allclose(last.K, res.F, rtol=0, atol=1e-12 * np.abs(res.F).max())
    np.testing.assert_allclose(last.N, res.G, rtol=0, atol=1e-12 * np.abs(res.G).max())
    Y0 = output_derivatives(np.asarray(odata.y), odata.dt, 2, 3)[np.asarray(odata.starts)[0]]
    assert last.cost == pytest.approx(Y0 @ res.P @ Y0, rel=1e-9)
    Y1 = output_derivatives(np.asarray(odata.y), odata.dt, 2, 3)[np.asarray(odata.starts)[1]]
    assert abs(Y1 @ res.P @ Y1 - Y0 @ res.P @ Y0) > 1e-3 * abs(Y0 @ res.P @ Y0)
    assert res.ls_residual == last.extra["ls_residual"] and res.ls_condition == last.extra["ls_condition"]
    assert all(h.extra["ls_condition"] != res.ls_condition for h in res.history[:2])
    Fs = [np.hstack([f16m.K0_SEED, np.zeros((2, 4))])] + [h.F for h in res.history]
    for j, h in enumerate(res.history):
        assert h.k == j
        want = np.linalg.norm((Fs[j + 1] - Fs[j]) @ U)
        assert h.step == pytest.approx(want, rel=1e-9, abs=1e-12 * np.linalg.norm(res.F))


def test_alg4_messages_name_the_algorithm(f16, odata):
    with pytest.raises(NotPersistentlyExcitingError, match=r"^alg4: iteration 0: the least-squares matrix Phi"):
        alg4(odata, f16.R, f16.gamma, f16m.K_ALG4, f16m.K0_SEED, 6, rcond=0.9)


def test_fd_weights_orders_up_to_2h_only():
    from uavgames.hinf.learning import fd_weights

    s = np.arange(-3, 4, dtype=float)
    w6 = fd_weights(6, 3)
    assert np.dot(w6, s**6) == pytest.approx(720.0, rel=1e-10)
    for deg in range(6):
        assert abs(np.dot(w6, s**deg)) <= 1e-9
    for bad in (-1, 7):
        with pytest.raises(ShapeError, match=r"a 7-point stencil gives derivatives of order 0\.\.6"):
            fd_weights(bad, 3)


def test_alg3_rank_message_and_a_later_singular_iteration(f16, sdata):
    """rcond just above 1 / cond_0: only the smallest singular value is cut (rank 44 < 45, at iteration 0);
    rcond between 1 / cond_1 and 1 / cond_0: iteration 0 passes and iteration 1 is the divergence error that
    quotes cond_0."""
    from uavgames.errors import RiccatiError

    res = alg3(sdata, f16.Q, f16.R, f16.gamma, f16.F0, f16.C)
    c0, c1 = res.history[0].extra["ls_condition"], res.history[1].extra["ls_condition"]
    assert c1 > 1.2 * c0
    with pytest.raises(NotPersistentlyExcitingError, match=r"\(90 x 45\) has numerical rank 44 < 45"):
        alg3(sdata, f16.Q, f16.R, f16.gamma, f16.F0, f16.C, rcond=1.001 / c0)
    with pytest.raises(RiccatiError) as e:
        alg3(sdata, f16.Q, f16.R, f16.gamma, f16.F0, f16.C, rcond=2.0 / (c0 + c1))
    assert str(e.value).startswith(f"alg3: iteration 1: the same data were exciting at iteration 0 (condition "
                                   f"number {c0:.3g})")


def test_alg3_initial_gain_with_one_unstable_mode_is_rejected():
    """random_plant(0) has one eigenvalue in the right half plane: with F0 = 0, P_0 (the Lyapunov solution of an
    A with one unstable mode and Q > 0) has exactly one negative eigenvalue (inertia)."""
    pl = random_plant(0)
    assert np.sum(np.linalg.eigvals(pl.A).real > 0) == 1
    F0 = np.zeros((pl.m, pl.n))
    P0 = sla.solve_continuous_lyapunov(pl.A.T, -pl.Q)
    w = np.linalg.eigvalsh(P0)
    assert w[0] < 0 < w[1]
    data = collect_data(pl, pl.F0, None, 0.1, 2 * min_data_groups(pl.n, pl.m, pl.p), np.random.default_rng(0))
    with pytest.raises(NotStabilizingError, match=r"^alg3: the value P_0 of the initial gain, learned from the data, "
                                                  r"is not positive semidefinite \(smallest eigenvalue "
                                                  + f"{w[0]:.3g}".replace("-", r"\-").replace(".", r"\.")):
        alg3(data, pl.Q, pl.R, pl.gamma, F0, pl.C)


def test_alg3_learns_a_singular_P():
    """A fourth state driven by d_1 that neither Q nor the other states see: P = blkdiag(P3, 0) exactly, and
    the learned P (smallest eigenvalue ~ 0, not negative beyond the tolerance) is accepted."""
    from uavgames.hinf.plant import make_plant

    pl = random_plant(1, n=3)
    A = sla.block_diag(pl.A, [[-1.0]])
    B = np.vstack([pl.B, np.zeros((1, pl.m))])
    D = np.vstack([pl.D, np.eye(1, pl.p)])
    C = np.hstack([pl.C, np.zeros((pl.q, 1))])
    Q = sla.block_diag(pl.Q, [[0.0]])
    F0 = np.hstack([pl.F0, np.zeros((pl.m, 1))])
    big = make_plant(A, B, C, D, Q, pl.R, pl.gamma, F0=F0)
    P, F, _ = _scipy_game(big)
    assert abs(P[-1]).max() <= 1e-10 * abs(P).max()
    data = collect_data(big, F0, None, 0.1, 2 * min_data_groups(4, pl.m, pl.p), np.random.default_rng(1))
    res = alg3(data, big.Q, big.R, big.gamma, F0, big.C)
    assert np.linalg.norm(res.F - F) <= 1e-4 * np.linalg.norm(F)
    assert abs(np.linalg.eigvalsh(res.P)[0]) <= 1e-6 * np.abs(res.P).max()
