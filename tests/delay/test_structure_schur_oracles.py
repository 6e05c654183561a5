"""delay._structure._schur_split / _parts against independent oracles (issue 13, second pass over the mutants
that the stopped mutmut run never reached).

Oracles, all computed here:

* ``det(s I - A0 - c A1) = prod_parts det(s I - T0 - c T1)^copies`` (numpy's det at a few complex ``(s, c)``),
  and ``prod_i (s - lam_i - c mu_i)`` for a ``'pair'`` part;
* the eigenvalues of ``A0`` from ``scipy.linalg.eigvals`` and ``mu = alpha + beta lam`` by construction;
* the documented kinds: a non-commuting ``A1`` (of any scale, the test is relative to ``||A1||_F``) is one
  general block returned as given; a commuting one (of any scale) splits into pairs; a 1 x 1 block is itself.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from delay_oracles import factorisation_error, with_spectrum
from uavgames.delay._structure import _parts, _schur_split

POINTS = [(0.3 + 0.7j, 0.4 - 0.2j), (-1.1 + 0.2j, 1.3 + 0.5j), (2.0 - 1.5j, -0.7 + 0.9j)]


def _factorisation_error(A0, A1, parts):
    """Largest relative error of the det factorisation over POINTS (and of the closed form of each pair)."""
    return max(factorisation_error(A0, A1, parts, POINTS))


def test_a_one_by_one_block_is_returned_as_itself_once():
    A0, A1 = np.array([[-2.0]]), np.array([[0.5]])
    parts = _schur_split(A0, A1)
    assert len(parts) == 1
    p = parts[0]
    assert p.kind == "pair" and p.copies == 1
    np.testing.assert_array_equal(p.A0, A0)
    np.testing.assert_array_equal(p.A1, A1)
    assert p.lam.tolist() == [-2.0 + 0j] and p.mu.tolist() == [0.5 + 0j]
    assert _factorisation_error(A0, A1, parts) <= 1e-12


def test_copies_of_identical_scalar_agents_multiply_through_the_split():
    """Three decoupled identical scalar agents: one block with 3 copies; det = (s + 2 - 0.5 c)^3."""
    A0, A1 = -2.0 * np.eye(3), 0.5 * np.eye(3)
    parts = _parts(A0, A1)
    assert len(parts) == 1 and parts[0].copies == 3 and parts[0].kind == "pair"
    assert _factorisation_error(A0, A1, parts) <= 1e-12
    assert parts[0].A0.shape == (1, 1)
    for s, c in POINTS:
        assert abs(np.prod(s - parts[0].lam - c * parts[0].mu) ** 3 - (s + 2 - 0.5 * c) ** 3) <= 1e-12


def test_a_tiny_non_commuting_delayed_matrix_is_still_one_general_block():
    """The triangularity test is relative to ||A1||_F: a random A1 of norm 1e-13 (and 1e-200) is as
    non-commuting as one of norm 1 and is returned whole, not cut into the Schur blocks of A0."""
    A0 = with_spectrum([complex(-1.0, 1.0), -2.0, -3.0], seed=31)
    R = np.random.default_rng(32).standard_normal((4, 4))
    for scale in (1e-13, 1e-200):
        A1 = scale * R
        parts = _schur_split(A0, A1)
        assert len(parts) == 1 and parts[0].kind == "general" and parts[0].copies == 1
        np.testing.assert_array_equal(parts[0].A0, A0)
        np.testing.assert_array_equal(parts[0].A1, A1)


def test_an_all_ones_delayed_matrix_is_not_treated_as_zero():
    """A1 = ones (rank one, not commuting with A0): one general block; the det factorisation holds."""
    A0 = np.array([[-1.0, 0.5, 0.0], [0.3, -2.0, 0.1], [0.2, 0.0, -3.0]])
    A1 = np.ones((3, 3))
    assert np.linalg.norm(A0 @ A1 - A1 @ A0) > 0.1
    parts = _schur_split(A0, A1)
    assert len(parts) == 1 and parts[0].kind == "general"
    np.testing.assert_array_equal(parts[0].A1, A1)
    assert _factorisation_error(A0, A1, parts) <= 1e-10
    # the same with A1 = 0: every Schur block a pair with mu = 0
    parts = _schur_split(A0, np.zeros((3, 3)))
    assert all(p.kind == "pair" for p in parts) and all(np.all(p.mu == 0) for p in parts)
    lam = np.concatenate([p.lam for p in parts])
    np.testing.assert_allclose(np.sort_complex(lam), np.sort_complex(sla.eigvals(A0)), atol=1e-10)


def test_a_large_commuting_delayed_matrix_splits_into_pairs():
    """A1 = 1e6 (0.2 I + 0.3 A0) commutes with A0: pairs with mu = 1e6 (0.2 + 0.3 lam); the rounding of
    Q^T A1 Q (~1e-10 here) is far below 1e-11 ||A1||_F."""
    A0 = with_spectrum([-1.0, complex(-0.5, 2.0), -3.0], seed=33)
    for scale in (1e6, 1e-6):
        A1 = scale * (0.2 * np.eye(4) + 0.3 * A0)
        parts = _schur_split(A0, A1)
        assert sorted((p.kind, p.A0.shape[0]) for p in parts) == [("pair", 1), ("pair", 1), ("pair", 2)]
        lam = np.concatenate([p.lam for p in parts])
        np.testing.assert_allclose(np.sort_complex(lam), np.sort_complex(sla.eigvals(A0)), atol=1e-10)
        for p in parts:
            np.testing.assert_allclose(p.mu, scale * (0.2 + 0.3 * p.lam), rtol=1e-9, atol=1e-9 * scale)


def test_interleaved_clusters_are_merged_into_one_general_block():
    """Schur order -1, -5, -1 - 1e-6, -5 - 1e-6 (an upper triangular A0 is its own real Schur form, checked):
    the two clusters interleave, so the only block triangular partition that keeps each cluster whole is the
    whole matrix -- no eigenvalue of a cluster is paired on its own."""
    diag = [-1.0, -5.0, -1.0 - 1e-6, -5.0 - 1e-6]
    A0 = np.triu(np.full((4, 4), 0.3))
    np.fill_diagonal(A0, diag)
    T0, _ = sla.schur(A0, output="real")
    np.testing.assert_array_equal(np.diag(T0), diag)
    A1 = 0.5 * A0
    parts = _schur_split(A0, A1)
    assert [(p.kind, p.A0.shape[0]) for p in parts] == [("general", 4)]
    assert _factorisation_error(A0, A1, parts) <= 1e-10
    # clusters one after the other (-1, -1 - 1e-6, -5, -5 - 1e-6): two general blocks of two
    order = [0, 2, 1, 3]
    B0 = np.triu(np.full((4, 4), 0.3))
    np.fill_diagonal(B0, [diag[i] for i in order])
    parts = _schur_split(B0, 0.5 * B0)
    assert [(p.kind, p.A0.shape[0]) for p in parts] == [("general", 2), ("general", 2)]
    assert _factorisation_error(B0, 0.5 * B0, parts) <= 1e-10


def test_two_clustered_complex_pairs_are_one_general_block():
    """-1 +- 2j and -1 +- (2 + 1e-6)j, A1 = 0.5 A0 (commuting): one 4 x 4 general block, which is never handed to
    the 1 x 1 / 2 x 2 pair fit; its eigenvalues are those of A0 (scipy's eigvals)."""
    A0 = with_spectrum([complex(-1.0, 2.0), complex(-1.0, 2.0 + 1e-6)], seed=34)
    A1 = 0.5 * A0
    parts = _schur_split(A0, A1)
    assert [(p.kind, p.A0.shape[0]) for p in parts] == [("general", 4)]
    np.testing.assert_allclose(np.sort_complex(sla.eigvals(parts[0].A0)), np.sort_complex(sla.eigvals(A0)),
                               atol=1e-8)
    assert _factorisation_error(A0, A1, parts) <= 1e-10
