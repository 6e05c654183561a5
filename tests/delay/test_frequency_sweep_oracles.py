"""delay.frequency ``_Sweep`` against independent oracles (issue 13, second pass of the mutation review).

Oracles: the eigenvalues of ``(j w I - A0)^-1 A1`` (retarded) and ``(w^2 I + j w A0 + A1)^-1 A1``
(distributed) computed in the test by ``numpy.linalg.solve`` + ``eigvals`` of the full matrix at each
frequency (the nonzero ones: as many as ``matrix_rank(A1)``); closed-form poles of a diagonal ``A0``;
the documented default range of ``sup_rho`` (``omega_max = 1.05 (||A0|| + ||beta A1||)``,
``omega_min = 1e-6 omega_max``) and the documented meaning of ``omega_hi`` (above it every ``|mu| < 1``),
checked on a dense grid.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

import uavgames.delay.frequency as frequency
from uavgames.delay import sup_rho


# ----------------------------------------------------------------------------- oracles
def _full_eigs(A0, A1, w, distributed):
    """All n eigenvalues of the sweep matrix at w, from the full matrices (nothing of the code under test)."""
    n = A0.shape[0]
    if distributed:
        P = (w * w) * np.eye(n) + 1j * w * A0 + A1
    else:
        P = 1j * w * np.eye(n) - A0
    return np.linalg.eigvals(np.linalg.solve(P, A1.astype(complex)))


def _rho_grid(A0, A1, ws, distributed):
    """max |mu| at every w of ws, batched (numpy solve and eigvals of the full matrices)."""
    n = A0.shape[0]
    w = np.asarray(ws, dtype=float)[:, None, None]
    P = (w * w) * np.eye(n) + 1j * w * A0 + A1 if distributed else 1j * w * np.eye(n) - A0
    K = np.linalg.solve(P, np.broadcast_to(A1.astype(complex), (w.shape[0], n, n)))
    return np.max(np.abs(np.linalg.eigvals(K)), axis=1)


def _nonzero_eigs(A0, A1, w, distributed):
    """The rank(A1) largest-modulus eigenvalues (the others are zero: the rank of the product)."""
    r = int(np.linalg.matrix_rank(A1))
    ev = _full_eigs(A0, A1, w, distributed)
    return ev[np.argsort(-np.abs(ev))][:r]


def _assert_same_multiset(got, want, rtol=1e-9):
    got, want = np.asarray(got), np.asarray(want)
    assert got.shape == want.shape
    if got.size == 0:
        return
    cost = np.abs(got[:, None] - want[None, :])
    i, j = linear_sum_assignment(cost)
    scale = max(1.0, float(np.max(np.abs(want))))
    assert np.max(cost[i, j]) <= rtol * scale, (got, want)


def _rot(a):
    return a * np.array([[0.0, 1.0], [-1.0, 0.0]])


RNG = np.random.default_rng(20261222)
A0_R = RNG.standard_normal((4, 4)) - 2.0 * np.eye(4)
A1_FULL = RNG.standard_normal((4, 4))
A1_RANK2 = RNG.standard_normal((4, 2)) @ RNG.standard_normal((2, 4))
WS = np.geomspace(1e-2, 30.0, 23)


A0_DIAG = np.diag([0.0, -1.0])  # a pole of (j w I - A0)^-1 at w = 0 exactly (diagonal: the Schur form is exact)
A1_2 = np.array([[1.0, 2.0], [3.0, 1.0]])


# ----------------------------------------------------------------------------- chunks and the one-by-one fallback
@pytest.fixture
def small_chunks(monkeypatch):
    # 8 entries per batch with n = 2: chunks of 2 frequencies, so 11 frequencies make 6 chunks
    monkeypatch.setattr(frequency, "_BATCH_ENTRIES", 8)


@pytest.mark.parametrize("distributed", [False, True])
def test_every_chunk_is_evaluated(small_chunks, distributed):
    # kills eig_many #31 (range(size, step): no chunk) and #32 (range(0, step): only the first chunks; with the
    # default chunk of 2^21 / n^2 frequencies that mutant loops ~10^5 times over empty chunks: a timeout
    # elsewhere, so these chunk tests come first in the file)
    sw = frequency._Sweep(A0_R[:2, :2], A1_FULL[:2, :2], distributed)
    ws = np.geomspace(0.1, 10.0, 11)
    ev = sw.eig_many(ws)
    for k, w in enumerate(ws):
        _assert_same_multiset(ev[k], _nonzero_eigs(A0_R[:2, :2], A1_FULL[:2, :2], w, distributed))


def test_a_singular_frequency_inside_a_chunk_falls_back_one_by_one(small_chunks):
    # w = 0 exactly (a pole) in the middle chunk: the batched solve raises, that chunk is redone by eig.
    # kills eig_many #88-#93 (the fallback's assignment: None, an empty or shifted slice, eig(None))
    sw = frequency._Sweep(A0_DIAG, A1_2, False)
    ws = np.array([0.5, 0.7, 0.0, 2.0, 3.0, 4.0])
    ev = sw.eig_many(ws)
    assert ev.shape == (6, 2)
    assert np.all(np.isinf(ev[2]))
    for k in (0, 1, 3, 4, 5):
        _assert_same_multiset(ev[k], _nonzero_eigs(A0_DIAG, A1_2, ws[k], False))
    rho = sw.rho_many(ws)
    assert rho[2] == np.inf and np.all(np.isfinite(np.delete(rho, 2)))


# ----------------------------------------------------------------------------- eig / eig_many values
@pytest.mark.parametrize("distributed", [False, True])
@pytest.mark.parametrize("A1", [A1_FULL, A1_RANK2], ids=["full-rank", "rank-2"])
def test_eig_and_eig_many_are_the_nonzero_eigenvalues(distributed, A1):
    # kills eig_many #39 (w^2 - j w A0: conjugated mu) and #57 (j w + T: -conj(mu)); |mu| is unchanged
    # by both, so only the complex values (whose arguments give the delays) tell
    sw = frequency._Sweep(A0_R, A1, distributed)
    r = int(np.linalg.matrix_rank(A1))
    assert sw.r == r
    ev = sw.eig_many(WS)
    assert ev.shape == (WS.size, r)
    for k, w in enumerate(WS):
        want = _nonzero_eigs(A0_R, A1, w, distributed)
        _assert_same_multiset(ev[k], want)
        _assert_same_multiset(sw.eig(float(w)), want)
    np.testing.assert_allclose(sw.rho_many(WS), [np.max(np.abs(_full_eigs(A0_R, A1, w, distributed))) for w in WS],
                               rtol=1e-9)


@pytest.mark.parametrize("distributed", [False, True])
def test_a_small_scale_system_keeps_its_rank(distributed):
    # kills __init__ #26 (rank cut n eps / s0: above s0 = 1e-8 itself, so r = 0 and no eigenvalue at all).
    # The sweep of (c A0, c A1) is that of (A0, A1) at w / c: scaling does not change the rank.
    c = 1e-8
    A0, A1 = c * A0_R, c * A1_FULL
    sw = frequency._Sweep(A0, A1, distributed)
    assert sw.r == 4
    ws = c * WS
    ev = sw.eig_many(ws)
    for k, w in enumerate(ws):
        _assert_same_multiset(ev[k], _nonzero_eigs(A0, A1, w, distributed))
    # the retarded one is scale-invariant: the same eigenvalues as the unit-scale system at w / c
    if not distributed:
        for k, w in enumerate(WS):
            _assert_same_multiset(ev[k], _nonzero_eigs(A0_R, A1_FULL, w, False))


@pytest.mark.parametrize("distributed", [False, True])
def test_no_delayed_term_means_no_eigenvalues(distributed):
    # kills __init__ #34 (r = 1 for A1 = 0), eig #7 (one zero eigenvalue), eig_many #12 (shape (k, 1)):
    # eig_many's documented shape is (len(ws), r) with r = rank(A1) = 0
    sw = frequency._Sweep(A0_R, np.zeros((4, 4)), distributed)
    assert sw.r == 0
    assert sw.eig(1.0).shape == (0,)
    assert sw.eig_many(WS).shape == (WS.size, 0)
    assert sw.rho(1.0) == 0.0
    np.testing.assert_array_equal(sw.rho_many(WS), np.zeros(WS.size))


# ----------------------------------------------------------------------------- singular / overflowing frequencies
def test_a_pole_gives_an_infinite_eigenvalue_per_nonzero_one():
    # kills eig #33-#36 (the LinAlgError branch: a 0-d array, None entries, a TypeError)
    sw = frequency._Sweep(A0_DIAG, A1_2, False)
    mu = sw.eig(0.0)
    assert mu.shape == (2,)
    assert np.all(np.isinf(mu))
    assert sw.rho(0.0) == np.inf


def test_an_overflowing_frequency_gives_inf_without_an_exception():
    # |mu| ~ 1e10 / 1e-300 exceeds the largest float: kills eig #42-#45 (the non-finite-K branch)
    A1 = 1e10 * A1_2
    sw = frequency._Sweep(A0_DIAG, A1, False)
    with np.errstate(all="ignore"):
        mu = sw.eig(1e-300)
    assert mu.shape == (2,)
    assert np.all(np.isinf(mu))


def test_eig_many_marks_only_the_overflowing_rows():
    # kills eig_many #75/#77 (one bad row sets the whole chunk to inf) and #85 (nan instead of inf)
    A1 = 1e10 * A1_2
    sw = frequency._Sweep(A0_DIAG, A1, False)
    ws = np.array([1e-300, 0.5, 1.0, 3.0])
    with np.errstate(all="ignore"):
        ev = sw.eig_many(ws)
        rho = sw.rho_many(ws)
    assert ev.shape == (4, 2)
    assert np.all(np.isinf(ev[0])) and rho[0] == np.inf
    for k in range(1, 4):
        _assert_same_multiset(ev[k], _nonzero_eigs(A0_DIAG, A1, ws[k], False))
    assert np.all(np.isfinite(rho[1:]))


# ----------------------------------------------------------------------------- the frequency bound
@pytest.mark.parametrize(
    "A0, A1, distributed",
    [
        (_rot(100.0), np.eye(2), False),   # |mu| = 1 / |w -+ 100|: >= 1 on [99, 101]
        (_rot(10.0), np.eye(2), True),     # mu = 1 / (w^2 -+ 10 w + 1): |mu| >= 1 on [9.80, 10]
        (_rot(0.5), 1e-3 * np.eye(2), True),  # |mu| >= 1 on [0.49597, 0.5]
    ],
    ids=["retarded-100", "distributed-10", "distributed-0.5"],
)
def test_omega_hi_is_above_every_unit_eigenvalue(A0, A1, distributed):
    # documented: above omega_hi every |mu| < 1.  Kills __init__ #8 (||A0|| taken as 2), omega_hi #7 (||A0|| * 2
    # for ||A0||^2) and #8 (||A0||^3): each puts the bound below a frequency with |mu| >= 1
    hi = frequency._Sweep(A0, A1, distributed).omega_hi()
    ws = np.linspace(0.01, 1.3 * np.linalg.norm(A0, 2), 20001)
    rho = _rho_grid(A0, A1, ws, distributed)
    assert np.any(rho >= 1.0)  # there are unit eigenvalues to bound
    assert hi > ws[rho >= 1.0].max()
    assert np.all(rho[ws > hi] < 1.0)


def test_sup_rho_default_range_is_the_documented_one():
    # omega_max = 1.05 (||A0|| + ||beta A1||) with the spectral norm, omega_min = 1e-6 omega_max.
    # Kills __init__ #8 (||A0|| = 2), #14/#16 (Frobenius norm of A1), omega_hi #16 (+1 instead of +1e-12)
    A0 = A0_R[:3, :3]
    A1 = np.array([[0.3, 1.2, 0.0], [0.0, 0.2, 0.7], [0.9, 0.0, 0.1]])
    assert not np.allclose(A0 @ A1, A1 @ A0)  # a general block: swept by _Sweep
    res = sup_rho(A0, 0.8, A1=A1, n_grid=16)
    hi = 1.05 * (np.linalg.norm(A0, 2) + np.linalg.norm(0.8 * A1, 2))
    lo, top = res.omega_searched
    assert top == pytest.approx(hi, rel=1e-12)
    assert lo == pytest.approx(1e-6 * hi, rel=1e-12)
