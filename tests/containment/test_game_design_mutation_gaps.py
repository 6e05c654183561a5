"""containment.game: plant checks one shape at a time, Theorem 10's and (5.47)/(5.50)'s numbers by
hand on a small plant, and the follower each error names (issue 13: mutation survivors)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import solve_continuous_are

from uavgames.containment.game import check_plant, design
from uavgames.containment.graphs import random_graph
from uavgames.errors import DesignConditionError, ShapeError

A = np.array([[-1.0, 1.0], [0.0, -1.0]])
B = np.eye(2)
D = np.array([[1.0], [0.0]])
Q = np.diag([1.0, 4.0])  # ||Q||_2 = 4, ||Q||_F = sqrt(17): the scale of Theorem 10's eigenvalue
R = np.eye(2)


def _graph():
    return random_graph(3, 2, np.random.default_rng(1))


@pytest.mark.parametrize("shapes", [
    dict(B=np.eye(3)[:, :2]),  # 3 rows, A is 2 x 2
    dict(C=np.eye(3)),  # 3 columns
    dict(D=np.ones((3, 1))),  # 3 rows
    dict(A=np.ones((2, 3))),
])
def test_each_plant_shape_is_checked_on_its_own(shapes):
    args = dict(A=A, B=B, C=np.eye(2), D=D) | shapes
    with pytest.raises(ShapeError, match="plant shapes do not fit"):
        check_plant(**args)


def test_a_wide_full_row_rank_output_is_accepted():
    """C = [1, 0] (1 x 2, rank 1 = its row count) on a stable A: (5.1) and Assumptions 7-8 hold."""
    p = check_plant(A, B, [[1.0, 0.0]], D)
    assert p.q == 1 and p.n == 2


def _independent_gare(cl, gamma):
    """P of (5.22) by SciPy's CARE on the stacked input [B D] with R = blkdiag(R / (c lambda), -gamma^2)."""
    Bs = np.hstack([B, D])
    Rs = np.block([[R / cl, np.zeros((2, 1))], [np.zeros((1, 2)), -gamma**2 * np.eye(1)]])
    return solve_continuous_are(A, Bs, Q, Rs)


def test_theorem10_eigenvalue_and_the_5_47_5_50_margins_by_hand():
    g = _graph()
    lam = g.node_lambdas()
    cl = np.array([2.0, 3.0, 4.0])
    gamma = 2.0
    p = check_plant(A, B, np.eye(2), D)
    d = design(p, g, Q, R, gamma, cl / lam)
    # (5.47) / (5.50): B R^-1 B' - f gamma^-2 D D' = I - f/4 diag(1, 0), relative to ||I|| = 1
    assert d.margin_547 == pytest.approx((0.75,) * 3, abs=1e-15)
    assert d.margin_550 == pytest.approx((0.5,) * 3, abs=1e-15)
    for f, c_l in zip(d.followers, cl):
        P = _independent_gare(c_l, gamma)
        np.testing.assert_allclose(f.P, P, rtol=1e-9, atol=1e-12)
        Qt = Q - P @ D @ D.T @ P / gamma**2
        assert f.theorem10_min_eig == pytest.approx(np.linalg.eigvalsh(Qt)[0] / 4.0, rel=1e-8)
        assert isinstance(f.residual, float) and 0.0 <= f.residual < 1e-10


def test_theorem10_error_names_the_first_failing_follower_and_its_eigenvalue():
    g = _graph()
    lam = g.node_lambdas()
    cl = np.array([2.0, 1.8, 4.0])  # followers 1 and 2 fail Theorem 10 at gamma = 0.6, by different amounts
    gamma = 0.6
    eig = [np.linalg.eigvalsh(Q - P @ D @ D.T @ P / gamma**2)[0]
           for P in (_independent_gare(c, gamma) for c in cl)]
    bad = [i for i, e in enumerate(eig) if e < 0]
    assert len(bad) >= 2 and eig[bad[0]] != pytest.approx(eig[bad[1]], rel=1e-3)  # the test's premise
    with pytest.raises(DesignConditionError) as exc:
        design(check_plant(A, B, np.eye(2), D), g, Q, R, gamma, cl / lam)
    msg = str(exc.value)
    assert f"for follower(s) {', '.join(str(i + 1) for i in bad)} it is not" in msg
    assert f"(follower {bad[0] + 1}: smallest eigenvalue {eig[bad[0]]:.4g})" in msg


@pytest.mark.parametrize("name, kw", [("Q", dict(Q=np.eye(3))), ("R", dict(R=np.eye(3)))])
def test_bad_weights_are_named(name, kw):
    args = dict(Q=Q, R=R) | kw
    with pytest.raises(ShapeError, match=rf"^gains\.{name} must be one 2 x 2 matrix or 3 of them"):
        design(check_plant(A, B, np.eye(2), D), _graph(), args["Q"], args["R"], 2.0, [1.0, 1.0, 1.0])
