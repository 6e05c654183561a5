"""delay._structure against independent oracles (issue 13, mutation review of the small delay modules).

Oracles:

* the factorisation ``det(s I - A0 - c A1) = prod_parts det(s I - T0 - c T1)^copies`` (numpy's det at random
  complex ``s`` and ``c``: a polynomial identity in two variables, so it checks the blocks, the similarity and
  the copy counts), and for a ``'pair'`` part ``det(s I - T0 - c T1) = prod_i (s - lam_i - c mu_i)``;
* the kind of each part from the construction (commuting ``A1 = alpha I + beta A0`` or a polynomial of ``A0``:
  pairs; a random ``A1``: one general block; a defective or clustered eigenvalue: a general block);
* norms, smallest singular values and spectral abscissae against numpy's dense SVD / eigvals of the whole matrix;
* partitions and clusters written out by hand.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse.linalg
from delay_oracles import factorisation_error, with_spectrum

import uavgames.delay._structure as S
from uavgames.delay._structure import (
    CLUSTER_RTOL,
    _abscissa,
    _block_norm2,
    _clusters,
    _norm2,
    _pair_of,
    _partition,
    _parts,
    _schur_split,
    _sigma_min,
    check_method,
)
from uavgames.errors import ParameterError

RNG_POINTS = [(0.3 + 0.7j, 0.4 - 0.2j), (-1.1 + 0.2j, 1.3 + 0.5j), (2.0 - 1.5j, -0.7 + 0.9j)]


def _check_factorisation(A0, A1, parts):
    pair, full = factorisation_error(A0, A1, parts, RNG_POINTS)
    assert pair <= 1e-10 and full <= 1e-9, (pair, full)


def test_seed_form_splits_into_pairs_with_mu_alpha_plus_beta_lam():
    A0 = with_spectrum([-1.0, complex(-0.5, 2.0), -3.0, complex(-0.2, 0.7)], seed=1)
    alpha, beta = 0.2, -0.3
    A1 = alpha * np.eye(6) + beta * A0
    parts = _parts(A0, A1)
    assert [p.kind for p in parts] == ["pair"] * 4
    assert sorted(p.A0.shape[0] for p in parts) == [1, 1, 2, 2]
    _check_factorisation(A0, A1, parts)
    lam = np.concatenate([p.lam for p in parts])
    np.testing.assert_allclose(np.sort_complex(lam), np.sort_complex(np.linalg.eigvals(A0)), atol=1e-10)
    for p in parts:
        np.testing.assert_allclose(p.mu, alpha + beta * p.lam, atol=1e-10)
        if p.lam.size == 2:  # lam[0] has Im > 0, lam[1] its conjugate
            assert p.lam[0].imag > 0 and p.lam[1] == p.lam[0].conjugate() and p.mu[1] == p.mu[0].conjugate()


def test_a_polynomial_of_a0_is_a_commuting_pair_too():
    A0 = with_spectrum([complex(-1.0, 1.5), -2.0, complex(-0.3, 4.0)], seed=2)
    A1 = 0.1 * A0 @ A0 - 0.5 * A0
    parts = _parts(A0, A1)
    assert all(p.kind == "pair" for p in parts) and len(parts) == 3
    _check_factorisation(A0, A1, parts)
    for p in parts:
        np.testing.assert_allclose(p.mu, 0.1 * p.lam**2 - 0.5 * p.lam, atol=1e-9)


def test_a_zero_delayed_matrix_gives_pairs_with_mu_zero():
    A0 = with_spectrum([complex(-1.0, 1.0), -2.0], seed=3)
    parts = _parts(A0, np.zeros((3, 3)))
    assert [p.kind for p in parts] == ["pair", "pair"]
    for p in parts:
        assert np.all(p.mu == 0) and np.all(p.A1 == 0)
    _check_factorisation(A0, np.zeros((3, 3)), parts)


def test_a_non_commuting_delayed_matrix_is_one_general_block():
    A0 = with_spectrum([complex(-1.0, 1.0), -2.0, -3.0], seed=4)
    A1 = np.random.default_rng(5).standard_normal((4, 4))
    parts = _parts(A0, A1)
    assert len(parts) == 1 and parts[0].kind == "general"
    np.testing.assert_array_equal(parts[0].A0, A0)
    np.testing.assert_array_equal(parts[0].A1, A1)
    _check_factorisation(A0, A1, parts)
    # nearly commuting (1e-8 off): still general
    A1 = 0.5 * A0 + 1e-8 * A1
    parts = _parts(A0, A1)
    assert len(parts) == 1 and parts[0].kind == "general"


def test_a_defective_or_clustered_eigenvalue_is_merged_into_a_general_block():
    # Jordan block of -1 (defective) and a distinct complex pair, A1 = 0.4 A0
    J = np.array([[-1.0, 1.0, 0.0, 0.0], [0.0, -1.0, 0.0, 0.0], [0.0, 0.0, -0.5, 2.0], [0.0, 0.0, -2.0, -0.5]])
    V = np.random.default_rng(6).standard_normal((4, 4)) + 3 * np.eye(4)
    A0 = V @ J @ np.linalg.inv(V)
    A1 = 0.4 * A0
    parts = _parts(A0, A1)
    kinds = sorted((p.kind, p.A0.shape[0]) for p in parts)
    assert kinds == [("general", 2), ("pair", 2)]
    _check_factorisation(A0, A1, parts)
    # two real eigenvalues closer than CLUSTER_RTOL (1 + |lam|): one general block; farther apart: two pairs
    for gap, want in ((0.5 * CLUSTER_RTOL * 2.0, [("general", 2)]), (3.0 * CLUSTER_RTOL * 2.0, [("pair", 1)] * 2)):
        A0 = with_spectrum([-1.0, -1.0 - gap], seed=7)
        parts = _parts(A0, 0.3 * A0)
        assert sorted((p.kind, p.A0.shape[0]) for p in parts) == want
        _check_factorisation(A0, 0.3 * A0, parts)


def test_clusters_merge_across_non_adjacent_blocks():
    """Schur order puts the two -1s apart (another eigenvalue between them): the merged range covers all three."""
    T0 = np.array([[-1.0, 0.3, 0.2], [0.0, -5.0, 0.4], [0.0, 0.0, -1.0 - 1e-6]])
    Q = np.linalg.qr(np.random.default_rng(8).standard_normal((3, 3)))[0]
    A0 = Q @ T0 @ Q.T
    parts = _schur_split(A0, 0.5 * A0)
    assert sum(p.A0.shape[0] for p in parts) == 3
    _check_factorisation(A0, 0.5 * A0, parts)
    gen = [p for p in parts if p.kind == "general"]
    assert len(gen) == 1 and gen[0].A0.shape[0] >= 2
    ev = np.linalg.eigvals(gen[0].A0)
    assert np.sum(np.abs(ev + 1.0) < 1e-4) == 2


def test_strongly_connected_components_with_copies():
    """A leader-follower chain of three identical agents (B, C) coupled one way: three identical strong blocks,
    each a 2 x 2 commuting pair, kept once with three copies."""
    B = np.array([[0.0, 1.0], [-2.0, -1.5]])
    C = 0.25 * np.eye(2) - 0.4 * B
    A0 = np.kron(np.eye(3), B)
    A0[2:4, 0:2] = A0[4:6, 2:4] = np.array([[0.0, 0.0], [1.0, 0.5]])
    A1 = np.kron(np.eye(3), C)
    parts = _parts(A0, A1)
    assert len(parts) == 1 and parts[0].copies == 3 and parts[0].kind == "pair"
    _check_factorisation(A0, A1, parts)
    # the reference path: connected components only (one block here), every part general
    ref = _parts(A0, A1, method="general")
    assert len(ref) == 1 and ref[0].kind == "general" and ref[0].copies == 1
    np.testing.assert_array_equal(ref[0].A0, A0)
    np.testing.assert_array_equal(ref[0].A1, A1)
    _check_factorisation(A0, A1, ref)
    # two decoupled identical agents: copies 2 on the reference path too
    A0d, A1d = np.kron(np.eye(2), B), np.kron(np.eye(2), C)
    ref = _parts(A0d, A1d, method="general")
    assert len(ref) == 1 and ref[0].copies == 2 and ref[0].kind == "general"
    _check_factorisation(A0d, A1d, ref)
    auto = _parts(A0d, A1d)
    assert len(auto) == 1 and auto[0].copies == 2 and auto[0].kind == "pair"
    _check_factorisation(A0d, A1d, auto)


def test_a_scalar_block_is_a_pair():
    parts = _parts(np.array([[-2.0]]), np.array([[0.5]]))
    assert len(parts) == 1 and parts[0].kind == "pair"
    assert parts[0].lam.tolist() == [-2.0 + 0j] and parts[0].mu.tolist() == [0.5 + 0j]
    diag = _parts(np.diag([-1.0, -2.0]), np.diag([0.3, 0.0]))
    assert sorted((p.lam[0].real, p.mu[0].real) for p in diag) == [(-2.0, 0.0), (-1.0, 0.3)]


def test_check_method():
    assert check_method("auto") == "auto" and check_method("general") == "general"
    with pytest.raises(ParameterError, match="method must be one of"):
        check_method("pair")


def test_partition_of_a_quasi_triangular_matrix():
    T = np.triu(np.ones((6, 6)))
    T[2, 1] = 0.5  # a 2 x 2 block at rows 1-2
    T[5, 4] = -1.0  # and at rows 4-5
    assert _partition(T) == [(0, 1), (1, 3), (3, 4), (4, 6)]
    assert _partition(np.array([[1.0]])) == [(0, 1)]
    assert _partition(np.array([[1.0, 2.0], [-3.0, 1.0]])) == [(0, 2)]
    assert _partition(np.triu(np.ones((3, 3)))) == [(0, 1), (1, 2), (2, 3)]


def test_clusters_by_hand():
    assert _clusters([]) == []
    ev = [np.array([-1.0 + 0j]), np.array([-3.0 + 0j]), np.array([-1.0005 + 0j]), np.array([-3.1 + 0j])]
    assert _clusters(ev) == [0, 1, 0, 3]
    # neighbours in the flat list, and a gap just above 1e-3 (1 + max |lam|) = 2.0025e-3
    assert _clusters([np.array([-1.0 + 0j]), np.array([-1.0005 + 0j])]) == [0, 0]
    assert _clusters([np.array([-1.0 + 0j]), np.array([-1.0025 + 0j])]) == [0, 1]
    # the tolerance is relative to 1 + max |lam|: 1e-3 (1 + 100) = 0.101 at |lam| = 100
    ev = [np.array([100.0 + 0j]), np.array([100.1 + 0j]), np.array([100.2 + 0j]), np.array([100.5 + 0j])]
    assert _clusters(ev) == [0, 0, 0, 3]
    # a 2 x 2 block's two eigenvalues belong to it; its conjugate pair clusters with a nearby 1 x 1
    ev = [np.array([-1 + 2j, -1 - 2j]), np.array([-5.0 + 0j]), np.array([-1 + 2.0005j, -1 - 2.0005j])]
    assert _clusters(ev) == [0, 1, 0]


def test_pair_of_2x2_blocks():
    t0 = np.array([[-0.5, 2.0], [-1.0, -0.5]])  # eigenvalues -0.5 +- j sqrt(2)
    alpha, beta = 0.3, -0.7
    lam, mu = _pair_of(t0, alpha * np.eye(2) + beta * t0)
    assert lam[0] == pytest.approx(complex(-0.5, math.sqrt(2.0)), abs=1e-14) and lam[1] == lam[0].conjugate()
    assert mu[0] == pytest.approx(alpha + beta * lam[0], abs=1e-14) and mu[1] == mu[0].conjugate()
    # a non-commuting t1 and a commuting one that is not alpha I + beta t0 cannot exist for distinct eigenvalues;
    # a non-commuting one is refused
    assert _pair_of(t0, np.array([[1.0, 0.0], [0.0, 0.0]])) is None
    # a 2 x 2 block with (nearly) equal eigenvalues is a cluster: refused
    tc = np.array([[-1.0, 1e-4], [-1e-4, -1.0]])
    assert _pair_of(tc, 0.5 * tc) is None
    # the commutation test is relative to ||t0|| ||t1||: a pair 5e-11 (relative) off commuting is refused at
    # every scale (here ||t0|| ||t1|| = 0.03 and 3e4), a commuting one is accepted at every scale
    E = np.array([[1.0, 0.0], [0.0, -1.0]])
    for scale in (0.1, 100.0):
        ts = scale * t0
        t1 = 0.5 * ts
        assert _pair_of(ts, t1) is not None
        assert _pair_of(ts, t1 + 3e-11 * np.linalg.norm(t1) * E) is None
    rng = np.random.default_rng(21)
    for _ in range(20):
        big = 1e3 * with_spectrum([complex(rng.uniform(-2, 0), rng.uniform(0.5, 3))], int(rng.integers(1e6)))
        assert _pair_of(big, 0.25 * np.eye(2) - 0.7 * big) is not None
    # the cluster test of a 2 x 2 block: |Im lam| <= 1e-3 (1 + |lam|) (= 2e-3 at |lam| = 1)
    for im, is_pair in ((1e-3, False), (1.9e-3, False), (2.5e-3, True)):
        tb = np.array([[-1.0, im], [-im, -1.0]])
        assert (_pair_of(tb, 0.5 * tb) is not None) is is_pair
    # a 2 x 2 block with real eigenvalues (never a real Schur block) is not a pair
    tr = np.array([[-1.0, 1.0], [0.0, -2.0]])
    assert _pair_of(tr, 0.5 * tr) is None
    # the fit t1 = alpha I + beta t0 is accepted to 10 TRIANGULAR_RTOL ||t1||: 3e-12 (relative) off is a pair
    ts = 0.1 * t0
    t1 = 0.5 * ts
    lam, mu = _pair_of(ts, t1 + 3e-12 * np.linalg.norm(t1) * E)
    assert mu[0] == pytest.approx(0.5 * lam[0], rel=1e-10)
    # 1 x 1
    lam, mu = _pair_of(np.array([[-2.0]]), np.array([[0.25]]))
    assert lam.tolist() == [-2.0 + 0j] and mu.tolist() == [0.25 + 0j]
    # a zero t1 commutes: mu = 0
    lam, mu = _pair_of(t0, np.zeros((2, 2)))
    assert np.all(mu == 0)


# =============================================================================
# norms, singular values, abscissa
# =============================================================================


def _blockdiag_perm(blocks, seed):
    A = sla.block_diag(*blocks)
    p = np.random.default_rng(seed).permutation(A.shape[0])
    return A[np.ix_(p, p)]


@pytest.fixture
def fresh_cache(monkeypatch):
    monkeypatch.setattr(S, "_NORM_CACHE", {})


@pytest.mark.usefixtures("fresh_cache")
def test_norms_of_small_and_large_matrices_against_dense_numpy():
    rng = np.random.default_rng(11)
    cases = [rng.standard_normal((5, 5)), rng.standard_normal((70, 70)), 1e-3 * rng.standard_normal((66, 66))]
    # upper triangular blocks (one-way coupling inside each block), sizes 30, 25, 20, permuted
    blocks = [np.triu(rng.standard_normal((k, k))) + 2 * np.eye(k) for k in (30, 25, 20)]
    blocks[1] *= 0.1  # the smallest singular value and the largest real part are in the middle block
    blocks[1] += 0.5 * np.eye(25)
    cases.append(_blockdiag_perm(blocks, 12))
    for A in cases:
        sv = np.linalg.svd(A, compute_uv=False)
        assert _norm2(A) == pytest.approx(sv[0], rel=1e-12)
        assert _sigma_min(A) == pytest.approx(sv[-1], rel=1e-9)
        assert _abscissa(A) == pytest.approx(np.max(np.linalg.eigvals(A).real), rel=1e-9, abs=1e-12)
    # the cache keeps the values of different matrices of the same shape apart, and norms apart from minima
    assert _norm2(cases[2]) < 1.0  # below the floor of a max(1, .) somewhere else
    A, B = cases[1], cases[1] + np.eye(70)
    for M in (A, B, A, B):
        sv = np.linalg.svd(M, compute_uv=False)
        assert _sigma_min(M) == pytest.approx(sv[-1], rel=1e-9)
        assert _norm2(M) == pytest.approx(sv[0], rel=1e-12)


def test_abscissa_of_one_by_one_and_empty_matrices():
    assert _abscissa(np.array([[-2.5]])) == -2.5
    assert _abscissa(np.zeros((0, 0))) == -math.inf
    # block triangular above 64: the largest over the strong components
    n = 80
    A = np.diag(-np.arange(1.0, n + 1)) + np.diag(np.ones(n - 1), -1)
    A[10, 10] = 0.25
    assert _abscissa(A) == pytest.approx(0.25, rel=1e-12)


@pytest.mark.usefixtures("fresh_cache")
def test_a_large_sparse_block_uses_lanczos_and_gets_the_largest_singular_value(monkeypatch):
    calls = []
    real = scipy.sparse.linalg.svds

    def spy(*args, **kwargs):
        calls.append(args[0].shape)
        return real(*args, **kwargs)

    monkeypatch.setattr(scipy.sparse.linalg, "svds", spy)
    n = 150
    # a sparse block with distinct singular values: bidiagonal
    B = np.diag(np.linspace(1.0, 3.0, n)) + np.diag(0.5 * np.ones(n - 1), 1)
    want = np.linalg.norm(B, 2)
    assert _block_norm2(B) == pytest.approx(want, rel=1e-10) and calls == [(n, n)]
    calls.clear()
    assert _norm2(_blockdiag_perm([B, 0.5 * B[:40, :40]], 13)) == pytest.approx(want, rel=1e-10)
    assert calls == [(n, n)]
    # dense (density >= 0.2) or <= 128 rows: the dense SVD
    calls.clear()
    D = np.random.default_rng(14).standard_normal((n, n))
    assert _block_norm2(D) == pytest.approx(np.linalg.norm(D, 2), rel=1e-12)
    small = B[:128, :128]
    assert _block_norm2(small) == pytest.approx(np.linalg.norm(small, 2), rel=1e-12)
    assert _block_norm2(B[:10, :10]) == pytest.approx(np.linalg.norm(B[:10, :10], 2), rel=1e-12)
    assert calls == []
    # 129 rows, sparse: Lanczos; exactly 20 % non-zero: dense
    assert _block_norm2(B[:129, :129]) == pytest.approx(np.linalg.norm(B[:129, :129], 2), rel=1e-10)
    assert calls == [(129, 129)]
    calls.clear()
    m = 130
    E = np.zeros((m, m))
    E.flat[np.random.default_rng(15).choice(m * m, size=m * m // 5, replace=False)] = 1.0
    assert np.count_nonzero(E) == 0.2 * E.size
    assert _block_norm2(E) == pytest.approx(np.linalg.norm(E, 2), rel=1e-12)
    assert calls == []
