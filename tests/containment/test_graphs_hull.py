"""Graphs of chapter 5 and the containment geometry, against independent computations.

* Assumption 9 on graphs built to break it one way at a time;
* the pinned Laplacian's spectrum from its definition, and the Jordan block of the seed's graph;
* on random Assumption-9 graphs: (5.4) == (5.5), the Lemma-3 target is in the hull, and a small
  containment error bounds the hull distance, ``dist_i <= |((H^-1 (x) I) xi)_i|``;
* the hull distance (SOCP) against scipy's SLSQP on the same QP and against closed forms.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from uavgames.containment.graphs import ContainmentGraph, diagonalisability, random_graph, seed_graph
from uavgames.containment.hull import (containment_target, global_errors, hull_distance, local_errors,
                                       target_weights)
from uavgames.errors import GraphError

RNG_SEEDS = range(8)


def test_seed_graph_matrices_from_the_definition():
    g = seed_graph()
    L = np.array([[0, 0, 0, 0], [-1, 1, 0, 0], [0, -1, 1, 0], [-1, 0, -1, 2]], float)
    np.testing.assert_array_equal(g.laplacian, L)
    for j in range(3):
        np.testing.assert_array_equal(g.psi(j), L / 3 + np.diag([1.0, 0, 0, 0]))
    np.testing.assert_array_equal(g.pinned_laplacian, L + np.diag([3.0, 0, 0, 0]))
    assert sorted(np.linalg.eigvals(g.pinned_laplacian).real) == pytest.approx([1, 1, 2, 3])
    np.testing.assert_array_equal(g.node_lambdas(), [3, 1, 1, 2])
    assert g.well_informed == (0,) and g.uninformed == (1, 2, 3) and g.assumption9


def test_seed_graph_pinned_laplacian_is_not_diagonalisable():
    """Eigenvalue 1 has algebraic multiplicity 2 and one eigenvector (rank(H - I) = 3)."""
    H = seed_graph().pinned_laplacian
    assert np.linalg.matrix_rank(H - np.eye(4)) == 3
    d = diagonalisability(H)
    k = int(np.argmin(np.abs(np.array(d.eigenvalues) - 1)))
    assert (d.algebraic[k], d.geometric[k]) == (2, 1) and not d.diagonalisable
    facts = seed_graph().remark_facts()
    assert facts["pinned_laplacian_nonsingular_m_matrix"] and all(facts["psi_nonsingular_m_matrix"])
    assert facts["pinned_laplacian_inverse_nonnegative"] and not facts["pinned_laplacian_diagonalisable"]


def test_diagonalisability_on_known_matrices():
    assert diagonalisability(np.diag([1.0, 1.0, 2.0])).diagonalisable
    assert not diagonalisability(np.array([[2.0, 1.0], [0.0, 2.0]])).diagonalisable
    R = np.random.default_rng(1).normal(size=(5, 5))
    assert diagonalisability(R @ np.diag([1.0, 2, 3, 4, 5]) @ np.linalg.inv(R)).diagonalisable


@pytest.mark.parametrize("A, G, words", [
    ([[0, 1], [1, 0]], [[1, 1], [1, 1]], ["cycle", "1, 2"]),
    ([[0, 0], [1, 0]], [[1, 1], [1, 0]], ["some leaders but not all", "2"]),
    ([[0, 0, 0], [1, 0, 0], [0, 0, 0]], [[1], [0], [0]], ["no directed path", "3"]),
    ([[0, 1], [0, 0]], [[1], [0]], ["listen to uninformed", "1 <- 2"]),
    ([[0, 0], [1, 0]], [[0, 0], [0, 0]], ["no follower is well-informed"]),
])
def test_assumption9_violations_name_the_followers(A, G, words):
    g = ContainmentGraph(np.array(A, float), np.array(G, float))
    assert not g.assumption9
    with pytest.raises(GraphError) as err:
        g.require_assumption9()
    for w in words:
        assert w in str(err.value)


@pytest.mark.parametrize("A, G", [([[1, 0], [0, 0]], [[1], [1]]), ([[0, -1], [0, 0]], [[1], [1]]),
                                  ([[0, 0], [0, 0]], [[1, 1]]), ([[0, np.nan], [0, 0]], [[1], [1]])])
def test_bad_matrices_are_named(A, G):
    with pytest.raises(GraphError):
        ContainmentGraph(np.array(A, float), np.array(G, float))


@pytest.mark.parametrize("seed", RNG_SEEDS)
def test_random_graphs_satisfy_assumption9_and_remark18(seed):
    rng = np.random.default_rng(seed)
    g = random_graph(int(rng.integers(2, 30)), int(rng.integers(1, 5)), rng)
    assert g.assumption9
    f = g.remark_facts()
    assert f["pinned_laplacian_nonsingular_m_matrix"] and all(f["psi_nonsingular_m_matrix"])
    assert f["pinned_laplacian_inverse_nonnegative"] and all(f["psi_inverse_nonnegative"])
    # acyclic: the eigenvalues are the diagonal entries, one per follower
    np.testing.assert_allclose(sorted(np.linalg.eigvals(g.pinned_laplacian).real), sorted(g.node_lambdas()),
                               atol=1e-6)


@pytest.mark.parametrize("seed", RNG_SEEDS)
def test_vanishing_containment_error_means_vanishing_hull_distance(seed):
    rng = np.random.default_rng(100 + seed)
    N, M = int(rng.integers(2, 12)), int(rng.integers(1, 5))
    g = random_graph(N, M, rng)
    Y = rng.uniform(-5, 5, size=(M, 3))
    # Lemma 3's target: rows of the weights are convex combinations, xi vanishes there, distance 0
    W = target_weights(g)
    assert np.all(W >= -1e-12) and np.allclose(W.sum(axis=1), 1.0)
    target = containment_target(g, Y)
    np.testing.assert_allclose(local_errors(g, target, Y), 0.0, atol=1e-10)
    assert np.all(hull_distance(target, Y) < 1e-7)
    # near the target: dist_i <= |((H^-1 (x) I) xi)_i|, and both shrink together
    H_inv = np.linalg.inv(g.pinned_laplacian)
    for scale in (1.0, 1e-2, 1e-4):
        y = target + scale * rng.normal(size=target.shape)
        xi = local_errors(g, y, Y)
        np.testing.assert_allclose(global_errors(g, y, Y), xi, atol=1e-12)  # (5.5) == (5.4)
        bound = np.linalg.norm(H_inv @ xi, axis=1)
        assert np.all(hull_distance(y, Y) <= bound + 1e-7)
        # Lemma 3's algebra: y - target = -(H^-1 (x) I) xi, so the bound is the distance to the target
        np.testing.assert_allclose(bound, np.linalg.norm(y - target, axis=1), rtol=1e-9, atol=1e-12)


def _slsqp_distance(p: np.ndarray, Y: np.ndarray) -> float:
    M = Y.shape[0]
    res = minimize(lambda a: np.sum((a @ Y - p) ** 2), np.full(M, 1 / M), jac=lambda a: 2 * Y @ (a @ Y - p),
                   bounds=[(0, 1)] * M, constraints=[{"type": "eq", "fun": lambda a: a.sum() - 1}], method="SLSQP",
                   options={"ftol": 1e-14, "maxiter": 500})
    return float(np.linalg.norm(res.x @ Y - p))


@pytest.mark.parametrize("seed", range(5))
def test_hull_distance_matches_a_second_solver(seed):
    rng = np.random.default_rng(seed)
    Y = rng.uniform(-2, 2, size=(int(rng.integers(2, 7)), 3))
    P = rng.uniform(-4, 4, size=(20, 3))
    ours = hull_distance(P, Y)
    ref = np.array([_slsqp_distance(p, Y) for p in P])
    np.testing.assert_allclose(ours, ref, atol=1e-6)


def test_hull_distance_closed_forms():
    tri = np.array([[0.0, 0, 0], [2, 0, 0], [0, 2, 0]])
    # above the face: the height; beyond a vertex: the distance to it; beyond an edge: to the segment
    P = np.array([[0.5, 0.5, 3.0], [-1.0, -1.0, 0.0], [2.0, 2.0, 0.0], [0.5, 0.5, 0.0]])
    np.testing.assert_allclose(hull_distance(P, tri), [3.0, np.sqrt(2), np.sqrt(2), 0.0], atol=1e-7)
    # a single leader: the hull is the point
    np.testing.assert_allclose(hull_distance(P, tri[:1]), np.linalg.norm(P, axis=1), atol=1e-12)
