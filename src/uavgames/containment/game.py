"""Each follower's local H-infinity game and its Nash OPFB gains (seed sections 5.2-5.3).

Follower ``i`` (``lambda_i`` its eigenvalue of the pinned Laplacian, ``c_i`` its coupling gain)
solves the GARE (5.22)

    P A + A'P - c_i lambda_i P B R_i^-1 B'P + gamma^-2 P D D'P + Q_i = 0,

i.e. the chapter-4 GARE with the control weight ``R_i / (c_i lambda_i)`` (:func:`solve_gare`,
verified residual, stabilizing).  Its Nash OPFB gains are (5.48)-(5.49)

    K_i = R_i^-1 B'P_i C^+,     N_i = gamma^-2 D'P_i C^+,

and Theorem 10's design matrices (5.41), (5.42), (5.30) follow; ``Qtilde_i`` must be positive
semidefinite for the proof (:class:`~uavgames.errors.DesignConditionError` otherwise).

Sign (seed-notes C4): with ``xi_i`` of (5.4) the stabilizing law is ``u_i = + c_i K_i xi_i``, the
form of Theorem 11 (``u = c K xi``), which in the modal coordinates is ``u = -c lambda K C delta``
of (5.14)/(5.46).  (5.13) prints ``u_i = -c_i K_i xi_i``, which puts the closed loop's eigenvalues
at ``eig(A + c_i lambda_i B K_i C)`` (unstable): :func:`uavgames.containment.certificate` computes both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from uavgames.containment.graphs import ContainmentGraph
from uavgames.core.arrays import readonly
from uavgames.errors import DesignConditionError, RankDeficientError, ShapeError
from uavgames.hinf.certificate import assumption4_holds, assumption5_holds, sufficient_condition_margin
from uavgames.linalg.riccati import solve_gare

__all__ = ["ContainmentPlant", "FollowerDesign", "ContainmentDesign", "design", "right_inverse", "check_plant", "q_hat",
           "q_block"]

FloatArray = NDArray[np.float64]

#: tolerance of the PSD tests, relative to the matrix norm
_PSD_RTOL = 1e-10


def right_inverse(C: FloatArray) -> FloatArray:
    """``C^+ = C'(CC')^-1`` (seed notation); needs full row rank."""
    return C.T @ np.linalg.inv(C @ C.T)


@dataclass(frozen=True, eq=False)
class ContainmentPlant:
    """The agents' LTI model (5.1)-(5.2): ``x' = Ax + Bu + Dw``, ``y = Cx`` (leaders: ``u = w = 0``)."""

    A: FloatArray
    B: FloatArray
    C: FloatArray
    D: FloatArray

    @property
    def n(self) -> int:
        return self.A.shape[0]

    @property
    def q(self) -> int:
        return self.C.shape[0]


def check_plant(A, B, C, D) -> ContainmentPlant:
    """Shapes, full row rank of ``C`` and Assumptions 7-8, with the fix in the message."""
    A, B, C, D = (np.atleast_2d(np.asarray(X, float)) for X in (A, B, C, D))
    n = A.shape[0]
    if A.shape != (n, n) or B.shape[0] != n or C.shape[1] != n or D.shape[0] != n:
        raise ShapeError(f"plant shapes do not fit: A {A.shape}, B {B.shape}, C {C.shape}, D {D.shape}; "
                         f"need A n x n, B n x m, C q x n, D n x p")
    rank = int(np.linalg.matrix_rank(C))
    if rank < C.shape[0]:
        raise RankDeficientError(f"plant.C ({C.shape[0]} x {C.shape[1]}) has rank {rank}: the seed needs a full "
                                 f"row-rank output matrix (5.1) for C^+ = C'(CC')^-1; remove the redundant rows")
    if not assumption4_holds(A, C):
        raise RankDeficientError("Assumption 7 does not hold: the row space of plant.C misses an unstable mode "
                                 "of A; measure that mode (add its direction to C)")
    if not assumption5_holds(C):
        raise RankDeficientError("Assumption 8 does not hold: the non-zero columns of plant.C are linearly "
                                 "dependent; give each measured state its own column")
    return ContainmentPlant(*(readonly(X) for X in (A, B, C, D)))


@dataclass(frozen=True, eq=False)
class FollowerDesign:
    """One follower's game: ``P`` of (5.22), gains (5.48)-(5.49), Theorem 10's matrices."""

    index: int
    lam: float  #: lambda_i
    c: float  #: c_i
    P: FloatArray
    K: FloatArray  #: (5.48), ``u_i = c_i K_i xi_i``
    N: FloatArray  #: (5.49), the seed's worst-case disturbance ``w_i = -N_i xi_i``
    Q_tilde: FloatArray  #: (5.41)
    residual: float  #: relative GARE residual
    theorem10_min_eig: float  #: smallest eigenvalue of Qtilde_i relative to ||Q_i||

    @property
    def theorem10_psd(self) -> bool:
        return self.theorem10_min_eig >= -_PSD_RTOL

    def R_ik(self, N_followers: int, B: FloatArray, R_tilde: FloatArray) -> FloatArray:
        """(5.42) ``R_ik = N^2 B'P_i Qtilde_i P_i B + Rtilde_ik`` (``Rtilde_ik > 0``)."""
        return N_followers**2 * B.T @ self.P @ self.Q_tilde @ self.P @ B + R_tilde


def q_hat(a_ik: float, neighbour: FollowerDesign, B: FloatArray, R_k: FloatArray, R_ik: FloatArray) -> FloatArray:
    """(5.30) ``Qhat_ik = a_ik Ptilde_k B R_k^-1 R_ik R_k^-1 B' Ptilde_k`` (with ``Ptilde_k = P_k``, Theorem 10)."""
    G = neighbour.P @ B @ np.linalg.inv(R_k)
    return a_ik * G @ R_ik @ G.T


def q_block(me: FollowerDesign, Q_hat_ik: FloatArray) -> FloatArray:
    """``Q_ik = blkdiag(Qtilde_i, Qhat_ik)`` of the graphical game's cost (5.26); Theorem 10 needs it PSD."""
    n = me.Q_tilde.shape[0]
    out = np.zeros((2 * n, 2 * n))
    out[:n, :n], out[n:, n:] = me.Q_tilde, Q_hat_ik
    return out


@dataclass(frozen=True, eq=False)
class ContainmentDesign:
    """Every follower's design with the checks of (5.47)/(5.50)."""

    plant: ContainmentPlant
    graph: ContainmentGraph
    gamma: float
    Q: tuple[FloatArray, ...]
    R: tuple[FloatArray, ...]
    followers: tuple[FollowerDesign, ...]
    #: smallest eigenvalue of ``B R_i^-1 B' - f gamma^-2 D D'`` relative to ``||B R_i^-1 B'||`` (f = 1, 2)
    margin_547: tuple[float, ...]
    margin_550: tuple[float, ...]

    @property
    def lambdas(self) -> FloatArray:
        return np.array([f.lam for f in self.followers])

    @property
    def c(self) -> FloatArray:
        return np.array([f.c for f in self.followers])

    @property
    def c_lambda_ok(self) -> bool:
        """``c_i >= 1 / lambda_i`` for every follower (the relaxed (5.47)/(5.50), end of Theorem 11's proof)."""
        return bool(np.all(self.c * self.lambdas >= 1.0 - 1e-12))

    @property
    def condition_547(self) -> bool:
        return self.c_lambda_ok and all(m >= -1e-12 for m in self.margin_547)

    @property
    def condition_550(self) -> bool:
        return self.c_lambda_ok and all(m >= -1e-12 for m in self.margin_550)

    @property
    def theorem10_psd(self) -> bool:
        return all(f.theorem10_psd for f in self.followers)


def design(plant: ContainmentPlant, graph: ContainmentGraph, Q, R, gamma: float, c) -> ContainmentDesign:
    """Solve every follower's GARE (5.22) and build its gains.

    ``Q``, ``R``: one matrix for all followers or a sequence of N; ``c``: N coupling gains.
    Raises :class:`DesignConditionError` when a ``Qtilde_i`` (5.41) is not PSD (Theorem 10's proof
    needs it), naming the followers, the smallest eigenvalue and what clears it.
    """
    N = graph.n_followers
    lam = graph.node_lambdas()
    Qs = _per_follower("Q", Q, N, plant.n)
    Rs = _per_follower("R", R, N, plant.B.shape[1])
    c = np.asarray(c, float).ravel()
    if c.shape != (N,):
        raise ShapeError(f"gains.c needs one coupling gain per follower ({N}); got {c.size}")
    Cp = right_inverse(plant.C)
    out = []
    for i in range(N):
        sol = solve_gare(plant.A, plant.B, Qs[i], Rs[i] / (c[i] * lam[i]), plant.D, gamma)
        P = np.asarray(sol.P)
        K = np.linalg.solve(Rs[i], plant.B.T @ P) @ Cp
        Nw = (plant.D.T @ P) @ Cp / gamma**2
        Qt = Qs[i] - P @ plant.D @ plant.D.T @ P / gamma**2
        scale = max(float(np.linalg.norm(Qs[i], 2)), np.finfo(float).tiny)
        mineig = float(np.linalg.eigvalsh(0.5 * (Qt + Qt.T))[0]) / scale
        out.append(FollowerDesign(i, float(lam[i]), float(c[i]), readonly(P), readonly(K), readonly(Nw),
                                  readonly(Qt), float(sol.residual), mineig))
    bad = [f for f in out if not f.theorem10_psd]
    if bad:
        f = bad[0]
        raise DesignConditionError(
            f"Theorem 10 needs Qtilde_i = Q_i - gamma^-2 P_i D D' P_i (5.41) positive semidefinite; for follower(s) "
            f"{', '.join(str(b.index + 1) for b in bad)} it is not (follower {f.index + 1}: smallest eigenvalue "
            f"{f.theorem10_min_eig * np.linalg.norm(Qs[f.index], 2):.4g}); lower gains.R or raise gains.gamma "
            f"(scaling all of gains.Q up does not help: P_i grows with Q_i and the subtracted term with its square)")
    m547 = tuple(sufficient_condition_margin(plant.B, Rs[i], plant.D, gamma, 1.0) for i in range(N))
    m550 = tuple(sufficient_condition_margin(plant.B, Rs[i], plant.D, gamma, 2.0) for i in range(N))
    return ContainmentDesign(plant, graph, float(gamma), tuple(Qs), tuple(Rs), tuple(out), m547, m550)


def _per_follower(name: str, X, N: int, size: int) -> list[FloatArray]:
    arr = np.asarray(X, float)
    if arr.ndim == 2:
        arr = np.broadcast_to(arr, (N,) + arr.shape)
    if arr.shape != (N, size, size):
        raise ShapeError(f"gains.{name} must be one {size} x {size} matrix or {N} of them; got shape {np.shape(X)}")
    return [readonly(a) for a in arr]
