"""Distributed formation law (2.35)-(2.46): per-agent == batched == Kronecker."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uavgames.control.backstepping import BacksteppingGains
from uavgames.errors import GraphError, ShapeError
from uavgames.formation.consensus import (
    Formation,
    consensus_errors,
    consensus_errors_agent,
    consensus_errors_kron,
    formation_force,
)
from uavgames.graphs import Digraph
from uavgames.models.quadrotor import QuadrotorParams

P = QuadrotorParams()


def random_spanning_graph(n, rng):
    """Random digraph in which every follower has a path from the leader."""
    A = np.zeros((n, n))
    g = np.zeros(n)
    order = rng.permutation(n)
    g[order[0]] = rng.uniform(0.5, 2)
    for k in range(1, n):  # a random tree
        parent = order[rng.integers(0, k)]
        A[order[k], parent] = rng.uniform(0.5, 2)
    extra = rng.random((n, n)) < 0.3
    np.fill_diagonal(extra, False)
    A = np.where(extra & (A == 0), rng.uniform(0.1, 1, (n, n)), A)
    g = np.where((rng.random(n) < 0.2) & (g == 0), rng.uniform(0.1, 1, n), g)
    return Digraph(A, g)


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 7), st.integers(0, 10_000))
def test_distributed_equals_global_kronecker(n, seed):
    rng = np.random.default_rng(seed)
    graph = random_spanning_graph(n, rng)
    form = Formation(graph, rng.normal(size=(n, 3)))
    xi, V = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    xi0, V0 = rng.normal(size=3), rng.normal(size=3)
    acc0 = rng.normal(size=3)
    kp, kv = consensus_errors_kron(form, xi, V, xi0, V0)
    edges = form.edges()
    pos = np.vstack([xi0, xi])
    vel = np.vstack([V0, V])
    bp, bv = consensus_errors(form, edges, edges.scatter(), edges.weighted_in_degree(), pos, vel)
    A, g = np.asarray(graph.adjacency), np.asarray(graph.pinning)
    for i in range(n):
        msgs = {int(j): (xi[j], V[j], form.offsets[j]) for j in np.flatnonzero(A[i] > 0)}
        leader = (xi0, V0) if g[i] > 0 else None
        ap, av = consensus_errors_agent(i, A[i], g[i], xi[i], V[i], form.offsets[i], msgs, leader)
        np.testing.assert_allclose(ap, kp[i], atol=1e-12)
        np.testing.assert_allclose(av, kv[i], atol=1e-12)
    np.testing.assert_allclose(bp, kp, atol=1e-12)
    np.testing.assert_allclose(bv, kv, atol=1e-12)
    # (2.43): global force from the Kronecker form equals the per-agent force
    gains = BacksteppingGains()
    m = P.mass
    Fg = np.array([0, 0, -m * P.g])
    F_glob = (np.kron(np.ones(n), m * acc0) - np.kron(np.ones(n), Fg)
              + m * np.kron(np.eye(n), np.diag(gains.kd)) @ kv.reshape(-1)
              + m * np.kron(np.eye(n), np.diag(gains.kp)) @ kp.reshape(-1))
    np.testing.assert_allclose(formation_force(bp, bv, acc0, gains, P).reshape(-1), F_glob, rtol=1e-12, atol=1e-12)


def test_formation_target_is_leader_plus_offset():
    graph = Digraph([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [1, 0, 0])
    form = Formation(graph, np.array([1.5, 0, 0, 3, 0, 0, 4.5, 0, 0]))  # stacked as in (2.58)
    xi0 = np.array([0.3, -0.2, 1.0])
    e_p, _ = consensus_errors_kron(form, xi0 + form.offsets, np.zeros((3, 3)), xi0, np.zeros(3))
    np.testing.assert_allclose(e_p, 0, atol=1e-15)


def test_missing_message_is_named():
    with pytest.raises(GraphError, match="follower 2 listens to follower 1"):
        consensus_errors_agent(1, np.array([1.0, 0.0]), 0.0, np.zeros(3), np.zeros(3), np.zeros(3), {}, None)
    with pytest.raises(GraphError, match="pinned"):
        consensus_errors_agent(0, np.array([0.0, 0.0]), 1.0, np.zeros(3), np.zeros(3), np.zeros(3), {}, None)


def test_bad_offsets_and_graph():
    graph = Digraph([[0, 0], [1, 0]], [1, 0])
    with pytest.raises(ShapeError, match=r"offsets must have shape \(2, 3\)"):
        Formation(graph, np.zeros((3, 3)))
    with pytest.raises(ShapeError, match="NaN"):
        Formation(graph, np.array([[0, 0, np.nan], [0, 0, 0]]))
    with pytest.raises(GraphError, match="follower 2"):
        Formation(Digraph([[0, 0], [0, 0]], [1, 0]), np.zeros((2, 3)))
