"""random_spanning_digraph: a spanning tree of the documented shape plus `extra` follower edges
(issue 13: its 46 mutants had no test in tests/graphs)."""

from __future__ import annotations

import numpy as np
import pytest

from uavgames.graphs import random_spanning_digraph


@pytest.mark.parametrize("n", [1, 2, 7, 30])
def test_without_extra_edges_it_is_a_tree_of_parents_before_each_follower(n):
    for seed in range(5):
        g = random_spanning_digraph(n, np.random.default_rng(seed), extra=0)
        A, pin = np.asarray(g.adjacency), np.asarray(g.pinning)
        assert A.shape == (n, n) and pin.shape == (n,)
        assert set(np.unique(A)) <= {0.0, 1.0} and set(np.unique(pin)) <= {0.0, 1.0}
        assert pin[0] == 1.0  # the first follower can only pick the leader
        np.testing.assert_array_equal(np.triu(A), 0.0)  # parents come before: j < i
        np.testing.assert_array_equal(A.sum(axis=1) + pin, 1.0)  # exactly one parent each
        assert g.has_spanning_tree_from_leader()


def test_extra_edges_are_follower_edges_on_top_of_the_tree_and_default_to_n_over_3():
    n = 12
    tree = random_spanning_digraph(n, np.random.default_rng(3), extra=0)
    full = random_spanning_digraph(n, np.random.default_rng(3), extra=6)
    At, Af = np.asarray(tree.adjacency), np.asarray(full.adjacency)
    np.testing.assert_array_equal(np.asarray(full.pinning), np.asarray(tree.pinning))  # same tree draws first
    assert np.all(Af >= At) and np.all(np.diag(Af) == 0.0)
    added = int((Af - At).sum())
    assert 1 <= added <= 6  # a repeated or existing pair adds nothing
    default = random_spanning_digraph(n, np.random.default_rng(3))
    explicit = random_spanning_digraph(n, np.random.default_rng(3), extra=n // 3)
    np.testing.assert_array_equal(np.asarray(default.adjacency), np.asarray(explicit.adjacency))
    assert not np.array_equal(np.asarray(default.adjacency), At)


def test_parents_are_uniform_over_the_leader_and_earlier_followers():
    """Follower i (0-based) picks the leader or one of followers 0..i-1, each with probability
    1/(i + 1): checked for followers 1, 2 and 3 over 4000 draws (4.5 standard deviations)."""
    rng = np.random.default_rng(11)
    counts = {i: np.zeros(i + 1) for i in (1, 2, 3)}
    trials = 4000
    for _ in range(trials):
        g = random_spanning_digraph(4, rng, extra=0)
        A = np.asarray(g.adjacency)
        for i, c in counts.items():
            c[0 if g.pinning[i] else 1 + int(np.argmax(A[i]))] += 1
    for i, c in counts.items():
        p = 1.0 / (i + 1)
        sigma = np.sqrt(trials * p * (1 - p))
        assert np.all(np.abs(c - trials * p) < 4.5 * sigma), (i, c)


def test_extra_edges_never_loop_on_a_node():
    for seed in range(20):
        g = random_spanning_digraph(5, np.random.default_rng(seed), extra=20)
        assert not np.any(np.diag(np.asarray(g.adjacency)))
