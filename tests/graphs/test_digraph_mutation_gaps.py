"""Digraph behaviour the mutation run found unpinned (docs/mutation.md): dtype of the pinning vector
(eq/hash contract), malformed 2-D pinning, the networkx export's node roles, follower order of the
import, the exact Assumption-2 messages, and the tolerance scaling of the M-matrix test."""

import networkx as nx
import numpy as np
import pytest

from uavgames.errors import GraphError
from uavgames.graphs.digraph import Digraph, is_m_matrix, is_z_matrix

A3 = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]


def test_integer_and_float_pinning_give_equal_graphs_with_equal_hashes():
    a, b = Digraph(A3, [1, 0, 0]), Digraph(np.array(A3, float), [1.0, 0.0, 0.0])
    assert a.pinning.dtype == np.float64 and a.adjacency.dtype == np.float64
    assert a == b and hash(a) == hash(b)
    assert len({a, b, Digraph(A3, [2.0, 0.0, 0.0])}) == 2


def test_hash_depends_on_the_graph():
    hashes = {hash(Digraph(A3, g)) for g in ([1, 0, 0], [2, 0, 0], [1, 1, 0], [1, 0, 1])}
    assert len(hashes) == 4


def test_non_square_2d_pinning_is_rejected_even_if_constant():
    """Only an N x N diagonal matrix is read as diag(g); a (2, 1) column for N = 1 is an error."""
    with pytest.raises(GraphError, match="pinning must be a vector of length N = 1"):
        Digraph([[0.0]], [[2.0], [2.0]])
    assert Digraph([[0.0]], [[2.0]]).pinning.tolist() == [2.0]


def test_to_networkx_node_roles():
    G = Digraph(A3, [1, 0, 0]).to_networkx()
    assert sorted(G.nodes) == [0, 1, 2, 3]
    assert G.nodes[0]["role"] == "leader"
    assert [G.nodes[i]["role"] for i in (1, 2, 3)] == ["follower"] * 3
    assert G.graph["leader"] == 0


def test_from_networkx_default_follower_order_is_sorted_then_insertion():
    G = nx.DiGraph()
    G.add_weighted_edges_from([("L", 3, 1.0), (3, 1, 2.0), (1, 2, 4.0)])  # inserted 3, 1, 2
    g = Digraph.from_networkx(G, leader="L")
    # sorted order 1, 2, 3: 3 pinned; 1 hears 3 with weight 2; 2 hears 1 with weight 4
    np.testing.assert_array_equal(g.pinning, [0, 0, 1])
    np.testing.assert_array_equal(g.adjacency, [[0, 0, 2], [4, 0, 0], [0, 0, 0]])
    H = nx.DiGraph()
    H.add_weighted_edges_from([(0, "b", 1.0), ("b", 7, 3.0)])  # 'b' and 7 cannot be sorted
    h = Digraph.from_networkx(H)
    np.testing.assert_array_equal(h.pinning, [1, 0])  # insertion order: 'b', 7
    np.testing.assert_array_equal(h.adjacency, [[0, 0], [3, 0]])


def test_assumption_2_messages_word_for_word():
    one = Digraph([[0, 0, 0], [1, 0, 0], [0, 0, 0]], [1, 0, 0])
    with pytest.raises(GraphError) as info:
        one.require_spanning_tree()
    msg = str(info.value)
    assert msg.startswith("Assumption 2 fails: follower 3 is not reachable from the leader (")
    assert "is singular); add an edge into it" in msg
    two = Digraph(A3, [0, 0, 1])
    with pytest.raises(GraphError) as info:
        two.require_spanning_tree()
    msg = str(info.value)
    assert msg.startswith("Assumption 2 fails: followers 1, 2 are not reachable from the leader (")
    assert "is singular); for each of them, add an edge into it" in msg


def test_m_matrix_of_the_empty_matrix_and_of_booleans():
    assert is_m_matrix(np.zeros((0, 0)))
    eye = np.eye(2, dtype=bool)
    assert is_z_matrix(eye) and is_m_matrix(eye)


@pytest.mark.parametrize(("diag", "nonsingular", "expected"), [
    # ||M||_2 < 1: s = 1, threshold tol = 1e-10
    ((1.5e-10, 0.5), True, True),
    ((1e-10, 0.5), True, False),          # Re lambda = tol * s exactly: not >
    # ||M||_2 = 3 (Frobenius 4.24): threshold 3e-10
    ((3.5e-10, 3.0, 3.0), True, True),
    ((1e-10, 3.0), True, False),
    # singular allowed: Re lambda >= -tol * s
    ((0.0, 1.0), False, True),            # with tol = 0 below: an exact zero eigenvalue passes >=
    ((-2e-10, 3.0), False, True),
    ((-4e-10, 3.0), False, False),
])
def test_m_matrix_tolerance_is_relative_to_the_2_norm(diag, nonsingular, expected):
    tol = 0.0 if diag == (0.0, 1.0) else 1e-10
    assert is_m_matrix(np.diag(diag), nonsingular=nonsingular, tol=tol) is expected


def test_non_diagonal_square_pinning_matrix_is_rejected():
    with pytest.raises(GraphError, match="pinning must be a vector of length N = 2"):
        Digraph([[0, 0], [1, 0]], [[1.0, 1.0], [0.0, 1.0]])
    assert Digraph([[0, 0], [1, 0]], [[1.0, 0.0], [0.0, 0.0]]).pinning.tolist() == [1.0, 0.0]


def test_negative_pinning_message_names_the_first_negative_gain():
    with pytest.raises(GraphError, match=r"^pinning gain g_2 = -1 is negative"):
        Digraph(A3, [0.0, -1.0, 0.5])
