"""Hull distance and Theorem 10's matrices at the edges the older tests left open (issue 13:
mutation survivors of containment.hull and containment.game)."""

from __future__ import annotations

import numpy as np
import pytest

from uavgames.containment.game import FollowerDesign, q_block
from uavgames.containment.hull import HullDistance, hull_distance
from uavgames.errors import ShapeError


@pytest.mark.parametrize("leaders", [np.zeros(3), np.zeros((0, 2)), np.zeros((2, 2, 2))])
def test_leaders_must_be_a_non_empty_matrix(leaders):
    with pytest.raises(ShapeError, match=r"leaders must be an \(M, q\) array of M >= 1 points"):
        HullDistance(leaders, 1)


def test_one_dimensional_outputs_hull_is_an_interval():
    """q = 1: the hull of leaders at -1 and 2 is [-1, 2]; distances and weights by hand."""
    Y = np.array([[-1.0], [2.0]])
    P = np.array([[-3.0], [0.5], [2.0], [7.0]])
    np.testing.assert_allclose(hull_distance(P, Y), [2.0, 0.0, 0.0, 5.0], atol=1e-7)
    W = HullDistance(Y, 4).weights(P)
    assert W.shape == (4, 2)
    np.testing.assert_allclose(W[0], [1.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(W[1] @ Y, [0.5], atol=1e-6)  # inside: the weights reproduce the point
    np.testing.assert_allclose(W[3], [0.0, 1.0], atol=1e-6)


def test_weights_are_a_distribution_and_the_distance_is_that_points():
    """Clipped at 0 and renormalised: each row is >= 0 and sums to 1 to rounding, and the distance
    returned is the distance to the hull point those weights give."""
    rng = np.random.default_rng(5)
    Y = rng.normal(size=(5, 3))
    P = rng.normal(scale=3.0, size=(6, 3))
    d = HullDistance(Y, 6)
    W = d.weights(P)
    assert np.all(W >= 0.0)
    np.testing.assert_allclose(W.sum(axis=1), 1.0, rtol=0, atol=4e-16)
    np.testing.assert_allclose(d(P), np.linalg.norm(W @ Y - P, axis=1), rtol=1e-8)  # a fresh solve


def test_single_leader_distance_is_to_that_point_for_every_output_size():
    for q in (1, 2, 4):
        y = np.arange(1.0, q + 1.0)[None, :]
        P = np.ones((3, q)) * np.array([[0.0], [1.0], [5.0]])
        W = HullDistance(y, 3).weights(P)
        np.testing.assert_array_equal(W, np.ones((3, 1)))
        np.testing.assert_allclose(hull_distance(P, y), np.linalg.norm(P - y, axis=1), rtol=1e-15)


def _design(P, Q_tilde):
    z = np.zeros((2, 2))
    return FollowerDesign(0, 1.0, 1.0, P, z, z, Q_tilde, 0.0, 0.0)


def test_R_ik_is_5_42_by_hand_for_three_followers():
    """(5.42) R_ik = N^2 B'P Qtilde P B + Rtilde; N = 3 separates N^2 from 2N and N^3."""
    P = np.array([[2.0, 0.5], [0.5, 1.0]])
    Qt = np.array([[1.0, 0.0], [0.0, 3.0]])
    B = np.array([[0.0], [1.0]])
    Rt = np.array([[0.7]])
    # P B = [0.5, 1]; Qt (P B) = [0.5, 3]; (P B)' Qt (P B) = 0.25 + 3 = 3.25
    np.testing.assert_allclose(_design(P, Qt).R_ik(3, B, Rt), [[9 * 3.25 + 0.7]], rtol=1e-15)
    np.testing.assert_allclose(_design(P, Qt).R_ik(1, B, Rt), [[3.25 + 0.7]], rtol=1e-15)


def test_q_block_is_blkdiag():
    Qt = np.array([[1.0, 0.2], [0.2, 2.0]])
    Qh = np.array([[5.0, -1.0], [-1.0, 6.0]])
    out = q_block(_design(np.eye(2), Qt), Qh)
    np.testing.assert_array_equal(out, np.block([[Qt, np.zeros((2, 2))], [np.zeros((2, 2)), Qh]]))


@pytest.mark.parametrize("dtype", [int, np.float32])
def test_error_forms_take_integer_and_single_precision_outputs(dtype):
    """(5.4) and (5.5) of integer or float32 outputs (a logged integer grid) equal the float64 ones."""
    from uavgames.containment.graphs import random_graph
    from uavgames.containment.hull import containment_target, global_errors, local_errors

    rng = np.random.default_rng(2)
    g = random_graph(5, 3, rng)
    y_f = rng.integers(-5, 5, size=(5, 2)).astype(dtype)
    y_l = rng.integers(-5, 5, size=(3, 2)).astype(dtype)
    ref = [f(g, y_f.astype(float), y_l.astype(float)) for f in (local_errors, global_errors)]
    for f, r in zip((local_errors, global_errors), ref):
        out = f(g, y_f, y_l)
        assert out.dtype == np.float64
        np.testing.assert_allclose(out, r, rtol=0, atol=1e-13)
    np.testing.assert_allclose(ref[0], ref[1], atol=1e-12)  # (5.4) == (5.5)
    np.testing.assert_array_equal(containment_target(g, y_l), containment_target(g, y_l.astype(float)))
