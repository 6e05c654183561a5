"""Tests of the leader-follower digraph (seed section 2.1.2, eqs. 2.7, 2.58-2.60)."""

from __future__ import annotations

import dataclasses

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uavgames.errors import GraphError
from uavgames.graphs import (
    Digraph,
    check_spanning_tree,
    is_m_matrix,
    is_z_matrix,
    require_spanning_tree,
    unreachable_followers,
)

SEED_GRAPHS = {
    "2.58": ([[0, 1, 0], [1, 0, 1], [0, 1, 0]], [1, 0, 0]),
    "2.59": ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [1, 0, 0]),
    "2.60": ([[0, 0], [1, 0]], [1, 0]),
}


def reachable_by_bfs(A: np.ndarray, g: np.ndarray) -> set[int]:
    """Independent oracle (no networkx): followers reachable from the leader."""
    frontier = [i for i in range(len(g)) if g[i] > 0]
    seen = set(frontier)
    while frontier:
        j = frontier.pop()
        for i in np.flatnonzero(A[:, j] > 0):  # edge j -> i iff a_ij > 0
            if int(i) not in seen:
                seen.add(int(i))
                frontier.append(int(i))
    return seen


# ------------------------------------------------------------ seed graphs
@pytest.mark.parametrize("name", SEED_GRAPHS)
def test_seed_graphs_satisfy_assumption_2(name):
    A, g = SEED_GRAPHS[name]
    G = Digraph(A, g)
    assert G.n == len(g)
    assert G.has_spanning_tree_from_leader() and check_spanning_tree(G)
    assert require_spanning_tree(G) is G
    assert unreachable_followers(G) == ()
    assert is_z_matrix(G.lg) and is_m_matrix(G.lg)
    assert np.all(np.linalg.eigvals(G.lg).real > 0)
    np.testing.assert_array_equal(G.laplacian.sum(axis=1), 0)


def test_seed_graph_matrices():
    G58 = Digraph(*SEED_GRAPHS["2.58"])
    assert G58.is_undirected
    np.testing.assert_array_equal(G58.in_degree, [1, 2, 1])
    np.testing.assert_array_equal(G58.laplacian, [[1, -1, 0], [-1, 2, -1], [0, -1, 1]])
    np.testing.assert_array_equal(G58.pinning_matrix, np.diag([1, 0, 0]))
    np.testing.assert_array_equal(G58.lg, [[2, -1, 0], [-1, 2, -1], [0, -1, 1]])
    # eigenvalues of this L + G are 2 - 2 cos((2k - 1) pi / 7), k = 1, 2, 3
    expected = [2 - 2 * np.cos((2 * k - 1) * np.pi / 7) for k in (1, 2, 3)]
    np.testing.assert_allclose(np.sort(np.linalg.eigvalsh(G58.lg)), expected, rtol=1e-12)

    G59 = Digraph(*SEED_GRAPHS["2.59"])
    assert not G59.is_undirected
    np.testing.assert_array_equal(G59.in_degree, [0, 1, 1])
    np.testing.assert_array_equal(G59.lg, [[1, 0, 0], [-1, 1, 0], [0, -1, 1]])
    np.testing.assert_allclose(np.linalg.eigvals(G59.lg), [1, 1, 1], atol=1e-6)  # triple (defective) eigenvalue
    assert G59.pinned == (0,)

    G60 = Digraph(*SEED_GRAPHS["2.60"])
    np.testing.assert_array_equal(G60.lg, [[1, 0], [-1, 1]])
    # edges of 2.60: leader -> 1 -> 2
    assert set(G60.to_networkx().edges) == {(0, 1), (1, 2)}


# ------------------------------------------------- unreachable followers
def test_single_unreachable_follower_message():
    G = Digraph([[0, 0, 0], [1, 0, 0], [0, 0, 0]], [1, 0, 0])
    assert not G.has_spanning_tree_from_leader() and not check_spanning_tree(G)
    assert G.unreachable_followers() == (2,)
    with pytest.raises(GraphError) as info:
        require_spanning_tree(G)
    msg = str(info.value)
    assert "follower 3" in msg
    assert "follower 1" not in msg and "follower 2" not in msg
    assert "add an edge into it from a reachable node or pin it to the leader (g_i > 0)" in msg


def test_several_unreachable_followers_message():
    # chain 1 -> 2 -> 3 pinned only at 3: followers 1 and 2 cannot hear the leader
    G = Digraph([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [0, 0, 1])
    with pytest.raises(GraphError, match=r"followers 1, 2 are not reachable") as info:
        G.require_spanning_tree()
    assert "add an edge into it from a reachable node or pin it to the leader (g_i > 0)" in str(info.value)
    assert np.min(np.abs(np.linalg.eigvals(G.lg))) < 1e-12
    assert not is_m_matrix(G.lg) and is_m_matrix(G.lg, nonsingular=False)


def test_no_pinning_at_all():
    G = Digraph([[0, 1], [1, 0]], [0, 0])
    assert G.unreachable_followers() == (0, 1)
    np.testing.assert_allclose(np.min(np.abs(np.linalg.eigvals(G.lg))), 0, atol=1e-12)


# ------------------------------------------------------------- networkx
@pytest.mark.parametrize("name", SEED_GRAPHS)
def test_networkx_round_trip(name):
    G = Digraph(*SEED_GRAPHS[name])
    H = G.to_networkx()
    assert isinstance(H, nx.DiGraph)
    assert H.graph["leader"] == 0 and set(H.nodes) == set(range(G.n + 1))
    for i in range(G.n):
        for j in range(G.n):
            if G.adjacency[i, j] > 0:
                assert H.edges[j + 1, i + 1]["weight"] == G.adjacency[i, j]
            else:
                assert not H.has_edge(j + 1, i + 1)
        assert H.has_edge(0, i + 1) == (G.pinning[i] > 0)
        assert H.in_degree(0) == 0
    assert Digraph.from_networkx(H, leader=0) == G


def test_from_networkx_with_labels_and_weights():
    H = nx.DiGraph()
    H.add_edge("L", "a", weight=2.5)
    H.add_edge("a", "b", weight=0.5)
    H.add_edge("b", "c")  # weight defaults to 1
    H.add_edge("c", "a", weight=3.0)
    G = Digraph.from_networkx(H, leader="L")
    # followers sorted: a, b, c
    np.testing.assert_array_equal(G.pinning, [2.5, 0, 0])
    np.testing.assert_array_equal(G.adjacency, [[0, 0, 3.0], [0.5, 0, 0], [0, 1.0, 0]])
    assert G.has_spanning_tree_from_leader()
    G2 = Digraph.from_networkx(H, leader="L", followers=["c", "b", "a"])
    np.testing.assert_array_equal(G2.pinning, [0, 0, 2.5])
    np.testing.assert_array_equal(G2.adjacency, [[0, 1.0, 0], [0, 0, 0.5], [3.0, 0, 0]])
    with pytest.raises(GraphError, match="leader node"):
        Digraph.from_networkx(H, leader="X")
    with pytest.raises(GraphError, match="every non-leader node exactly once"):
        Digraph.from_networkx(H, leader="L", followers=["a", "b"])
    H.add_edge("a", "L")
    with pytest.raises(GraphError, match="leader receives no information"):
        Digraph.from_networkx(H, leader="L")
    with pytest.raises(GraphError, match="DiGraph"):
        Digraph.from_networkx(nx.Graph([(0, 1)]))
    S = nx.DiGraph([(0, 1), (1, 1)])
    with pytest.raises(GraphError, match="self-loop"):
        Digraph.from_networkx(S)
    with pytest.raises(GraphError, match="only the leader"):
        Digraph.from_networkx(_only_leader())


def _only_leader():
    H = nx.DiGraph()
    H.add_node(0)
    return H


# ------------------------------------------------------------ validation
@pytest.mark.parametrize(
    "A,g,match",
    [
        ([[0, 1, 0], [1, 0, 1]], [1, 0], "square"),
        ([[0, np.nan], [1, 0]], [1, 0], "a_12 is not finite"),
        ([[0, -1], [1, 0]], [1, 0], "a_12 = -1 is negative"),
        ([[0, 1], [1, 2]], [1, 0], "self-loop at follower 2"),
        ([[0, 1], [1, 0]], [1, 0, 0], "length N = 2"),
        ([[0, 1], [1, 0]], [1, -0.5], "g_2 = -0.5 is negative"),
        ([[0, 1], [1, 0]], [np.inf, 0], "g_1 is not finite"),
        (np.zeros((0, 0)), [], "no followers"),
        ([["a", "b"], ["c", "d"]], [0, 0], "numeric"),
    ],
)
def test_validation(A, g, match):
    with pytest.raises(GraphError, match=match):
        Digraph(A, g)


def test_immutability_equality_and_diag_pinning():
    G = Digraph(*SEED_GRAPHS["2.59"])
    with pytest.raises(dataclasses.FrozenInstanceError):
        G.pinning = np.zeros(3)  # type: ignore[misc]
    with pytest.raises(ValueError):
        G.adjacency[0, 1] = 5.0
    A = np.array(SEED_GRAPHS["2.59"][0], dtype=float)
    G2 = Digraph(A, np.diag([1.0, 0, 0]))  # G = diag(g) is accepted too
    assert G2 == G and hash(G2) == hash(G)
    A[1, 0] = 7.0  # no aliasing of the input
    assert G2.adjacency[1, 0] == 1.0
    assert G != Digraph(*SEED_GRAPHS["2.58"])
    assert "Digraph(" in repr(G)


# ------------------------------------------------------------- M-matrices
def test_m_matrix_helpers():
    assert is_z_matrix([[2, -1], [-1, 2]])
    assert not is_z_matrix([[1, 1], [0, 1]])
    assert is_m_matrix([[2, -1], [-1, 2]])
    assert not is_m_matrix([[1, -1], [-1, 1]])  # singular
    assert is_m_matrix([[1, -1], [-1, 1]], nonsingular=False)
    assert not is_m_matrix([[-1, 0], [0, 1]], nonsingular=False)  # Z but not M
    assert not is_m_matrix([[1, 1], [0, 1]])  # positive eigenvalues but not Z
    with pytest.raises(GraphError, match="square"):
        is_m_matrix(np.ones((2, 3)))


@st.composite
def random_graphs(draw):
    N = draw(st.integers(1, 8))
    density = draw(st.floats(0.0, 0.6))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    A = np.where(rng.random((N, N)) < density, rng.uniform(0.1, 2.0, (N, N)), 0.0)
    np.fill_diagonal(A, 0.0)
    g = np.where(rng.random(N) < draw(st.floats(0.0, 0.5)), rng.uniform(0.1, 2.0, N), 0.0)
    return Digraph(A, g)


@settings(max_examples=300, deadline=None)
@given(random_graphs())
def test_spanning_tree_iff_lg_nonsingular_m_matrix(G):
    reach = reachable_by_bfs(G.adjacency, G.pinning)
    spanning = reach == set(range(G.n))
    assert G.has_spanning_tree_from_leader() == spanning
    assert set(G.unreachable_followers()) == set(range(G.n)) - reach
    LG = G.lg
    # L + G is always a (possibly singular) M-matrix
    assert is_z_matrix(LG) and is_m_matrix(LG, nonsingular=False)
    sigma_min = np.linalg.svd(LG, compute_uv=False)[-1]
    eig = np.linalg.eigvals(LG)
    if spanning:
        assert is_m_matrix(LG)
        assert np.all(eig.real > 0)
        assert sigma_min > 1e-10
    else:
        assert not is_m_matrix(LG)
        assert sigma_min < 1e-12 * max(1.0, np.linalg.norm(LG))
        assert np.min(np.abs(eig)) < 1e-8
        with pytest.raises(GraphError, match="not reachable from the leader"):
            G.require_spanning_tree()
    # networkx round trip
    assert Digraph.from_networkx(G.to_networkx()) == G
