"""J^c of (2.46), Theorem 2, and the per-link delay model's matrices; bad graphs and gains."""

from __future__ import annotations

import numpy as np
import pytest

from delay_oracles import (  # tests/delay_oracles.py (tests/ is on pytest's pythonpath)
    SEED_GRAPHS,
    assert_same_roots,
)
from uavgames.control.backstepping import BacksteppingGains, error_matrix
from uavgames.errors import GraphError, ShapeError
from uavgames.formation.matrices import (
    formation_matrix,
    physical_delay_matrices,
    seed_delay_matrices,
    theorem2,
)
from uavgames.graphs import Digraph

GAINS = BacksteppingGains()


def test_single_agent_formation_matrix_is_the_error_matrix_of_2_33():
    np.testing.assert_array_equal(formation_matrix([[1.0]], GAINS), error_matrix(GAINS))


def test_formation_matrix_eigenvalues_are_the_per_eigenvalue_quadratics():
    """Each eigenvalue mu of L+G gives s^2 + mu kd s + mu kp = 0 per axis (J^c ~ block triangular)."""
    rng = np.random.default_rng(3)
    A = (rng.random((5, 5)) < 0.4) * rng.uniform(0.5, 2.0, (5, 5))
    np.fill_diagonal(A, 0.0)
    g = np.array([1.0, 0, 0, 0.5, 0])
    d = Digraph(A, g)
    Jc = formation_matrix(d, GAINS)
    expect = []
    for mu in np.linalg.eigvals(d.lg):
        for kp, kd in zip(GAINS.kp, GAINS.kd):
            expect.extend(np.roots([1.0, mu * kd, mu * kp]))
    assert_same_roots(np.linalg.eigvals(Jc), np.array(expect), 1e-6)
    # L + G given as a matrix gives the same J^c
    np.testing.assert_array_equal(formation_matrix(d.lg, GAINS), Jc)


@pytest.mark.parametrize("name", sorted(SEED_GRAPHS))
def test_theorem2_on_seed_graphs(name):
    r = theorem2(Digraph(*SEED_GRAPHS[name]), GAINS)
    assert r.spanning_tree and r.lg_nonsingular_m_matrix and r.hurwitz
    assert r.max_real_eig < 0
    assert r.jc_eigenvalues.shape == (6 * len(SEED_GRAPHS[name][1]),)


def test_theorem2_without_spanning_tree_reports_not_hurwitz():
    r = theorem2(Digraph([[0, 0], [0, 0]], [1, 0]), GAINS)  # follower 2 hears nobody
    assert not r.spanning_tree and not r.lg_nonsingular_m_matrix and not r.hurwitz
    assert abs(r.max_real_eig) < 1e-12


@pytest.mark.parametrize("name", sorted(SEED_GRAPHS))
def test_physical_model_is_the_seed_system_at_zero_delay(name):
    d = Digraph(*SEED_GRAPHS[name])
    A0, A1 = physical_delay_matrices(d, GAINS)
    np.testing.assert_allclose(A0 + A1, formation_matrix(d, GAINS), atol=1e-15)
    # the local terms -(D+G) are undelayed (block diagonal per agent); the neighbour terms +A are delayed
    N = d.n
    lower = A1[3 * N:, :3 * N]
    np.testing.assert_allclose(lower, np.kron(d.adjacency, np.diag(GAINS.kp)))
    # L + G as an array gives the same model
    B0, B1 = physical_delay_matrices(d.lg, GAINS)
    np.testing.assert_allclose(B0, A0)
    np.testing.assert_allclose(B1, A1)
    J, bJ = seed_delay_matrices(d, GAINS, beta=0.5)
    np.testing.assert_allclose(bJ, 0.5 * J)


def test_bad_graph_and_gains():
    with pytest.raises(GraphError, match="not an L \\+ G"):
        formation_matrix([[1.0, 0.5], [0.0, 1.0]], BacksteppingGains())
    with pytest.raises(GraphError, match="row 1"):
        physical_delay_matrices([[1.0, -2.0], [0.0, 1.0]], BacksteppingGains())
    with pytest.raises(TypeError, match="BacksteppingGains"):
        theorem2([[1.0]], {"K1": (1, 1, 1)})
    with pytest.raises(ShapeError):
        formation_matrix(np.ones((2, 3)), BacksteppingGains())
