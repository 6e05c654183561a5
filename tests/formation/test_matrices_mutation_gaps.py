"""formation.matrices at the edges the older tests left open (issue 13: mutation survivors): an
L + G matrix's tolerance rules at their bounds and scale, Theorem 2 on a matrix without a spanning
tree, the verdict as a dict, the seed forms' default beta, argument names in errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from uavgames.control.backstepping import BacksteppingGains
from uavgames.errors import GraphError, ParameterError, ShapeError
from uavgames.formation.matrices import formation_matrix, seed_delay_matrices, theorem2

GAINS = BacksteppingGains()


def test_graph_lg_is_named_in_shape_errors():
    with pytest.raises(ShapeError, match="graph_lg"):
        formation_matrix(np.ones((2, 3)), GAINS)


@pytest.mark.parametrize("big", [0.5, 10.0])
def test_positive_off_diagonal_tolerance_is_1e_12_of_max_1_and_the_largest_entry(big):
    """Off-diagonal entries up to 1e-12 * max(1, max|LG|) are rounding, beyond it they are rejected."""
    scale = max(1.0, big)
    tol = 1e-12 * scale
    for off, ok in ((tol, True), (0.75 * tol, True), (1.5 * tol, False)):
        LG = np.array([[big, off], [-big, big]])
        if ok:
            formation_matrix(LG, GAINS)
        else:
            with pytest.raises(GraphError, match=r"entry \(1,2\) = .* is positive"):
                formation_matrix(LG, GAINS)


@pytest.mark.parametrize("big", [0.5, 10.0])
def test_negative_row_sum_tolerance_is_1e_12_of_max_1_and_the_largest_entry(big):
    scale = max(1.0, big)
    tol = 1e-12 * scale
    for short, ok in ((tol, True), (0.75 * tol, True), (1.5 * tol, False)):
        LG = np.array([[big, 0.0], [-big, big - short]])  # row 2 sums to -short
        if ok:
            formation_matrix(LG, GAINS)
        else:
            with pytest.raises(GraphError, match=r"row 2 sums to .* < 0"):
                formation_matrix(LG, GAINS)
    # the first offending row is the one named
    LG = np.array([[1.0, 0.0, 0.0], [-1.0, 0.5, 0.0], [0.0, -1.0, 0.2]])
    with pytest.raises(GraphError, match="row 2 sums to"):
        formation_matrix(LG, GAINS)


def test_theorem2_of_a_matrix_without_a_spanning_tree():
    """L + G = [[1, 0], [0, 0]]: follower 2 has no neighbour and no pin.  Singular, so not a
    nonsingular M-matrix (it is a singular one), no spanning tree, and J^c has a zero eigenvalue."""
    r = theorem2(np.array([[1.0, 0.0], [0.0, 0.0]]), GAINS)
    assert r.spanning_tree is False
    assert r.lg_nonsingular_m_matrix is False
    np.testing.assert_allclose(r.lg_eigenvalues, [1.0, 0.0], atol=0)
    assert r.hurwitz is False and r.max_real_eig == pytest.approx(0.0, abs=1e-12)
    # with a pin on follower 2 and the edge 2 -> 1 removed: a tree again (both pinned)
    r2 = theorem2(np.array([[1.0, 0.0], [0.0, 2.0]]), GAINS)
    assert r2.spanning_tree is True and r2.lg_nonsingular_m_matrix is True and r2.hurwitz is True
    np.testing.assert_allclose(r2.lg_eigenvalues, [2.0, 1.0], atol=0)


def test_theorem2_pinning_is_the_row_sum_of_L_plus_G():
    """A chain leader -> 1 -> 2: row 2 of L + G sums to 0 (no pin); a tree through follower 1."""
    LG = np.array([[1.0, 0.0], [-1.0, 1.0]])
    r = theorem2(LG, GAINS)
    assert r.spanning_tree is True and r.lg_nonsingular_m_matrix is True
    # the same rows with follower 1's pin moved to follower 2: follower 1 is unreachable
    r_bad = theorem2(np.array([[0.0, 0.0], [-1.0, 2.0]]), GAINS)
    assert r_bad.spanning_tree is False


def test_theorem2_to_dict_is_strict_json_of_the_verdict():
    r = theorem2(np.array([[2.0, -1.0], [0.0, 1.0]]), GAINS)
    d = r.to_dict()
    assert set(d) == {"lg_eigenvalues", "jc_eigenvalues", "lg_nonsingular_m_matrix", "spanning_tree", "hurwitz",
                      "max_real_eig"}
    assert d["lg_eigenvalues"] == [[2.0, 0.0], [1.0, 0.0]]
    assert d["jc_eigenvalues"] == [[float(z.real), float(z.imag)] for z in r.jc_eigenvalues]
    assert len(d["jc_eigenvalues"]) == 12  # 2 followers x (position, velocity) x 3 axes
    assert (d["lg_nonsingular_m_matrix"], d["spanning_tree"], d["hurwitz"]) == (True, True, True)
    assert d["max_real_eig"] == r.max_real_eig < 0
    json.loads(json.dumps(d, allow_nan=False))


def test_seed_delay_matrices_default_beta_is_one_and_named_when_bad():
    LG = np.array([[2.0, -1.0], [0.0, 1.0]])
    A0, A1 = seed_delay_matrices(LG, GAINS)
    np.testing.assert_array_equal(A1, A0)
    np.testing.assert_array_equal(seed_delay_matrices(LG, GAINS, 0.5)[1], 0.5 * A0)
    with pytest.raises((ParameterError, ShapeError, TypeError, ValueError), match="beta"):
        seed_delay_matrices(LG, GAINS, [1.0, 2.0])


def test_the_entry_and_row_named_are_the_first_beyond_the_tolerance_not_a_rounding_one():
    """scale = 10: an earlier entry of 5e-12 (inside the tolerance 1e-11) is not the one named."""
    LG = np.array([[10.0, 5e-12, 0.0], [-10.0, 10.0, 0.5], [0.0, -10.0, 10.0]])
    with pytest.raises(GraphError, match=r"entry \(2,3\) = 0.5 is positive"):
        formation_matrix(LG, GAINS)
    LG = np.array([[10.0, 0.0, 0.0], [-10.0, 10.0 - 5e-12, 0.0], [0.0, -10.0, 9.0]])  # row 2: -5e-12, row 3: -1
    with pytest.raises(GraphError, match="row 3 sums to -1 < 0"):
        formation_matrix(LG, GAINS)


def test_theorem2_of_a_leaderless_cycle():
    """Two followers following each other, neither pinned: L + G = [[1, -1], [-1, 1]] has row sums 0,
    so no pin and no spanning tree from the leader (and it is singular)."""
    r = theorem2(np.array([[1.0, -1.0], [-1.0, 1.0]]), GAINS)
    assert r.spanning_tree is False and r.lg_nonsingular_m_matrix is False and r.hurwitz is False
