"""Containment errors (5.4)-(5.10), the target of Lemma 3 and the exact distance to the leaders'
convex hull (Definition 2).

Index slip: (5.4) prints ``g_ij (y_j^f - y_i^l)``; the term is ``g_ij (y_j^l - y_i^f)`` (a leader's
output minus the follower's), which is what (5.5) and Lemma 3 use (docs/seed-notes.md, C1).
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavgames.containment.graphs import ContainmentGraph
from uavgames.errors import AnalysisError, ShapeError

__all__ = ["local_errors", "global_errors", "containment_target", "target_weights", "HullDistance",
           "hull_distance"]

FloatArray = NDArray[np.float64]


def local_errors(graph: ContainmentGraph, y_f: ArrayLike, y_l: ArrayLike) -> FloatArray:
    """``xi_i = sum_k a_ik (y_k - y_i) + sum_j g_ij (y_j^l - y_i)`` (5.4), per follower.

    ``y_f``: (..., N, q) follower outputs, ``y_l``: (..., M, q) leader outputs -> (..., N, q).
    """
    y_f = np.asarray(y_f, float)
    y_l = np.asarray(y_l, float)
    A, G = graph.follower_adjacency, graph.leader_pinning
    return (A @ y_f - A.sum(axis=1)[:, None] * y_f) + (G @ y_l - G.sum(axis=1)[:, None] * y_f)


def global_errors(graph: ContainmentGraph, y_f: ArrayLike, y_l: ArrayLike) -> FloatArray:
    """The global form (5.5) ``xi = -sum_j (psi_j (x) I_q)(y^f - 1_N (x) y_j^l)``, as (..., N, q)."""
    y_f = np.asarray(y_f, float)
    y_l = np.asarray(y_l, float)
    out = np.zeros_like(y_f)
    for j in range(graph.n_leaders):
        out -= graph.psi(j) @ (y_f - y_l[..., j : j + 1, :])
    return out


def target_weights(graph: ContainmentGraph) -> FloatArray:
    """(N, M) weights ``W[:, j] = H^-1 psi_j 1_N`` of Lemma 3 (5.7)-(5.8): rows sum to 1, entries >= 0
    under Assumption 9, so each follower's target is a convex combination of the leaders."""
    H = graph.pinned_laplacian
    ones = np.ones(graph.n_followers)
    return np.column_stack([np.linalg.solve(H, graph.psi(j) @ ones) for j in range(graph.n_leaders)])


def containment_target(graph: ContainmentGraph, y_l: ArrayLike) -> FloatArray:
    """Where ``xi = 0`` puts the followers (5.7): ``(H^-1 (x) I) sum_j (psi_j (x) I) 1 (x) y_j^l`` -> (N, q)."""
    return target_weights(graph) @ np.asarray(y_l, float)


class HullDistance:
    """Euclidean distance of points to ``conv{leaders}`` (Definition 2), solved exactly.

    One second-order-cone program per call, separable by point (a small QP per follower,
    ``min ||sum_j gamma_j y_j - p||`` over the simplex), compiled once by cvxpy and solved by
    Clarabel: ``d = HullDistance(leaders); d(points)``.  The returned distance is recomputed from
    the solver's weights after clipping them at 0 and renormalising them to sum 1, so it is the exact
    distance to a point of the hull (an upper bound on the true distance, tight to the solver's tolerance).
    """

    def __init__(self, leaders: ArrayLike, n_points: int) -> None:
        Y = np.asarray(leaders, float)
        if Y.ndim != 2 or Y.shape[0] == 0:
            raise ShapeError(f"leaders must be an (M, q) array of M >= 1 points; got shape {Y.shape}")
        self.leaders = Y
        self.n_points = int(n_points)
        M = Y.shape[0]
        self._P = cp.Parameter((self.n_points, Y.shape[1]))
        self._W = cp.Variable((self.n_points, M), nonneg=True)
        resid = self._W @ Y - self._P
        self._prob = cp.Problem(cp.Minimize(cp.sum(cp.norm(resid, 2, axis=1))), [cp.sum(self._W, axis=1) == 1])

    def weights(self, points: ArrayLike) -> FloatArray:
        P = np.asarray(points, float)
        if P.shape != (self.n_points, self.leaders.shape[1]):
            raise ShapeError(f"points must have shape {(self.n_points, self.leaders.shape[1])}; got {P.shape}")
        if not np.all(np.isfinite(P)):
            raise AnalysisError("hull distance of a non-finite point; the run diverged before this sample")
        if self.leaders.shape[0] == 1:
            return np.ones((self.n_points, 1))
        self._P.value = P
        try:
            self._prob.solve(solver=cp.CLARABEL)
        except cp.error.SolverError as exc:  # pragma: no cover - solver failure is reported, not hidden
            raise AnalysisError(f"hull distance: Clarabel failed ({exc})") from exc
        if self._prob.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or self._W.value is None:
            raise AnalysisError(f"hull distance: the solver ended with status {self._prob.status!r}")
        W = np.clip(self._W.value, 0.0, None)
        return W / W.sum(axis=1, keepdims=True)

    def __call__(self, points: ArrayLike) -> FloatArray:
        W = self.weights(points)
        return np.linalg.norm(W @ self.leaders - np.asarray(points, float), axis=1)


def hull_distance(points: ArrayLike, leaders: ArrayLike) -> FloatArray:
    """``dist(p_i, conv{leaders})`` for each row of ``points`` (N, q) -> (N,)."""
    P = np.atleast_2d(np.asarray(points, float))
    return HullDistance(leaders, P.shape[0])(P)
