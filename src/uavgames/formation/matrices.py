"""The seed's formation error dynamics as delay-system matrices (seed section 2.3, eqs. 2.45-2.52).

* :func:`formation_matrix` - the closed-loop formation error matrix ``J^c``
  of (2.46) for the leader-follower law of :mod:`uavgames.formation.law`;
* :func:`theorem2` - Theorem 2: ``L + G`` a nonsingular M-matrix => ``J^c`` Hurwitz;
* :func:`seed_delay_matrices` - ``(A0, A1) = (J^c, beta J^c)`` of the seed's
  forms (2.48) and (2.52);
* :func:`physical_delay_matrices` - ``(A0, A1)`` of the per-link delay model
  (each follower's own state undelayed, its neighbours' states late).

The matrices feed the generic delay toolkit :mod:`uavgames.delay`
(``sup_rho``, ``rightmost_roots``, ``delay_margin``, ``lmi_corrected``, ...).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from uavgames.control.backstepping import BacksteppingGains
from uavgames.delay._common import ComplexArray, FloatArray, _as_real_scalar, _sorted_desc
from uavgames.errors import GraphError
from uavgames.graphs.digraph import Digraph, is_m_matrix
from uavgames.linalg.checks import as_square

__all__ = [
    "formation_matrix",
    "seed_delay_matrices",
    "physical_delay_matrices",
    "theorem2",
    "Theorem2Result",
]


# =============================================================================
# input checks
# =============================================================================
def _check_gains(gains: Any) -> BacksteppingGains:
    if not isinstance(gains, BacksteppingGains):
        raise TypeError(
            f"gains must be a uavgames.control.backstepping.BacksteppingGains, got {type(gains).__name__}; "
            "build one with BacksteppingGains(K1=(...), K2=(...))."
        )
    return gains


def _graph_parts(graph_lg: Any) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(L + G, adjacency A, diagonal d + g) from a Digraph or an L + G matrix."""
    if isinstance(graph_lg, Digraph):
        return graph_lg.lg, np.array(graph_lg.adjacency), graph_lg.in_degree + graph_lg.pinning
    LG = as_square("graph_lg", graph_lg)
    if LG.shape[0] == 0:
        raise GraphError("graph_lg is empty; pass L + G for N >= 1 followers.")
    off = LG - np.diag(np.diag(LG))
    scale = max(1.0, float(np.max(np.abs(LG))))
    if np.any(off > 1e-12 * scale):
        i, j = np.argwhere(off > 1e-12 * scale)[0]
        raise GraphError(
            f"graph_lg is not an L + G matrix: entry ({i + 1},{j + 1}) = {LG[i, j]:g} is positive, but the "
            "off-diagonal entries of L + G are -a_ij <= 0; pass L + G (or a Digraph)."
        )
    g = LG.sum(axis=1)
    if np.any(g < -1e-12 * scale):
        i = int(np.flatnonzero(g < -1e-12 * scale)[0])
        raise GraphError(
            f"graph_lg is not an L + G matrix: row {i + 1} sums to {g[i]:g} < 0, but the row sums of L + G are "
            "the pinning gains g_i >= 0; pass L + G (or a Digraph)."
        )
    return LG, np.maximum(-off, 0.0), np.diag(LG).copy()


# =============================================================================
# Theorem 2: J^c of (2.46)
# =============================================================================
def formation_matrix(graph_lg: Digraph | ArrayLike, gains: BacksteppingGains) -> FloatArray:
    """Closed-loop formation error matrix ``J^c`` of seed eq. (2.46).

    ``J^c = [[0, I_{3N}], [-(L+G) kron (K1 K2 + I), -(L+G) kron (K1 + K2)]]``
    for the state ``x^c = [e_p^c; e_v^c]`` (agent-major, axis-minor stacking
    of (2.36)).

    Parameters
    ----------
    graph_lg : Digraph or array_like, shape (N, N)
        The graph, or ``L + G`` itself.
    gains : BacksteppingGains
        Diagonal K1, K2 of (2.22).

    Returns
    -------
    ndarray, shape (6N, 6N)
    """
    gains = _check_gains(gains)
    LG, _, _ = _graph_parts(graph_lg)
    N = LG.shape[0]
    n = 3 * N
    J = np.zeros((2 * n, 2 * n))
    J[:n, n:] = np.eye(n)
    J[n:, :n] = -np.kron(LG, np.diag(gains.kp))
    J[n:, n:] = -np.kron(LG, np.diag(gains.kd))
    return J


def seed_delay_matrices(
    graph_lg: Digraph | ArrayLike, gains: BacksteppingGains, beta: float = 1.0
) -> tuple[FloatArray, FloatArray]:
    """``(A0, A1) = (J^c, beta J^c)`` of the seed's forms (2.48) and (2.52)."""
    beta = _as_real_scalar("beta", beta)
    J = formation_matrix(graph_lg, gains)
    return J, beta * J


def physical_delay_matrices(graph_lg: Digraph | ArrayLike, gains: BacksteppingGains) -> tuple[FloatArray, FloatArray]:
    """``(A0, A1)`` of the per-link delay model ``x' = A0 x + A1 x(t - tau)``.

    Each follower i uses its own position and velocity undelayed and
    receives neighbour j's position and velocity ``tau`` seconds late:

    ``e_pi(t) = sum_j a_ij (xi_j(t-tau) - Delta_j - xi_i(t) + Delta_i) + g_i (xi_0(t-tau) - xi_i(t) + Delta_i)``

    (and ``e_vi`` likewise with velocities), then the force of (2.43) gives
    ``V_i' = V_0' + (K1 + K2) e_vi + (I + K1 K2) e_pi`` (with ``F = F_d``).

    State: ``x = [delta; delta']`` with ``delta_i = xi_i - Delta_i - xi_0``
    (per-follower formation error, agent-major, axis-minor).  For a constant
    leader (the leader's reference is constant in error coordinates, so
    ``xi_0(t - tau) = xi_0``):

    ``A0 = [[0, I], [-(D+G) kron Kp, -(D+G) kron Kd]]``,
    ``A1 = [[0, 0], [A kron Kp, A kron Kd]]``,

    with ``Kp = I + K1 K2``, ``Kd = K1 + K2``, ``D`` the in-degrees, ``G`` the
    pinning gains and ``A`` the adjacency.  ``A0 + A1`` equals ``J^c`` (2.46):
    at ``tau = 0`` the model is the seed's (2.45).  Whether the leader's
    signal ``g_i xi_0`` is also delayed does not change ``A0, A1``: for a
    moving leader it adds the forcing ``g_i (xi_0(t - tau) - xi_0(t))``, a
    tracking lag of about ``V_0 tau``, not a change of stability.

    Parameters
    ----------
    graph_lg : Digraph or array_like, shape (N, N)
        The graph, or ``L + G`` (then ``A = -offdiag(L+G)`` and
        ``D + G = diag(L+G)``).
    gains : BacksteppingGains

    Returns
    -------
    (A0, A1) : ndarrays, shape (6N, 6N)
    """
    gains = _check_gains(gains)
    _, A, dg = _graph_parts(graph_lg)
    N = A.shape[0]
    n = 3 * N
    Kp = np.diag(gains.kp)
    Kd = np.diag(gains.kd)
    A0 = np.zeros((2 * n, 2 * n))
    A0[:n, n:] = np.eye(n)
    A0[n:, :n] = -np.kron(np.diag(dg), Kp)
    A0[n:, n:] = -np.kron(np.diag(dg), Kd)
    A1 = np.zeros((2 * n, 2 * n))
    A1[n:, :n] = np.kron(A, Kp)
    A1[n:, n:] = np.kron(A, Kd)
    return A0, A1


@dataclass(frozen=True)
class Theorem2Result:
    """Theorem 2 (seed): eigenvalues of ``L + G`` and of ``J^c``, and the verdict."""

    lg_eigenvalues: ComplexArray
    jc_eigenvalues: ComplexArray
    lg_nonsingular_m_matrix: bool
    spanning_tree: bool
    hurwitz: bool
    max_real_eig: float

    def to_dict(self) -> dict[str, Any]:
        return {
            "lg_eigenvalues": [[float(z.real), float(z.imag)] for z in self.lg_eigenvalues],
            "jc_eigenvalues": [[float(z.real), float(z.imag)] for z in self.jc_eigenvalues],
            "lg_nonsingular_m_matrix": self.lg_nonsingular_m_matrix,
            "spanning_tree": self.spanning_tree,
            "hurwitz": self.hurwitz,
            "max_real_eig": self.max_real_eig,
        }


def theorem2(graph_lg: Digraph | ArrayLike, gains: BacksteppingGains) -> Theorem2Result:
    """Theorem 2: ``L + G`` a nonsingular M-matrix => ``J^c`` Hurwitz.

    Returns the eigenvalues of ``L + G`` and ``J^c`` (sorted, descending real
    part), whether ``L + G`` is a nonsingular M-matrix, whether the graph has
    a spanning tree rooted at the leader (Assumption 2), and whether ``J^c``
    is Hurwitz.  Nothing is raised for a graph that fails Assumption 2: the
    verdict says so.
    """
    gains = _check_gains(gains)
    LG, A, dg = _graph_parts(graph_lg)
    g = np.maximum(dg - A.sum(axis=1), 0.0)
    tree = Digraph(A, g).has_spanning_tree_from_leader()
    Jc = formation_matrix(LG, gains)
    ev = np.linalg.eigvals(Jc)
    smax = float(np.max(ev.real))
    return Theorem2Result(
        lg_eigenvalues=_sorted_desc(np.linalg.eigvals(LG)),
        jc_eigenvalues=_sorted_desc(ev),
        lg_nonsingular_m_matrix=bool(is_m_matrix(LG, nonsingular=True)),
        spanning_tree=bool(tree),
        hurwitz=bool(smax < 0),
        max_real_eig=smax,
    )

