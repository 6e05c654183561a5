"""Distributed backstepping formation (seed section 2.3.1, eqs. 2.35-2.46).

Node numbering: the leader is node 0, followers are nodes 1..N (row ``i`` of
a ``(N+1, ...)`` array is node ``i``).  Follower ``i`` (1-based) listens to
follower ``j`` with weight ``a_ij`` and to the leader with pinning gain
``g_i``; its formation target is ``xi_0 + Delta_i``.

Position and velocity consensus errors (2.35), (2.40)::

    e_pi = sum_j a_ij ((xi_j - Delta_j) - (xi_i - Delta_i)) + g_i (xi_0 - (xi_i - Delta_i))
    e_vi = sum_j a_ij (V_j - V_i) + g_i (V_0 - V_i)

i.e. ``e_p = ((L+G) (x) I_3)(1 (x) xi_0 + Delta - xi)`` (2.39), and the
desired force of follower ``i`` is (2.43)::

    F_i = m V_0' - F_g + m (K1 + K2) e_vi + m (I + K1 K2) e_pi

which is (2.22) with ``(x1, x2, V_d') = (e_pi, e_vi, V_0')``.  Every follower
needs the leader's acceleration ``V_0'`` -- also those not pinned to the
leader -- so (2.43) is distributed only if ``V_0'`` is known to all (a
pre-agreed leader trajectory); see docs/seed-notes.md (N14).

Three implementations, tested equal to 1e-12:

* :func:`consensus_errors_kron` -- the global Kronecker form, literally;
* :func:`consensus_errors` -- the batched (vectorised) form used in simulation,
  also accepting per-link *received* values (delays, loss);
* :func:`consensus_errors_agent` -- one agent from its own state and the
  messages of its in-neighbours only (the distributed computation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uavgames.control.backstepping import BacksteppingGains, desired_force
from uavgames.core.arrays import readonly
from uavgames.errors import GraphError, ShapeError
from uavgames.graphs import Digraph
from uavgames.models.quadrotor import QuadrotorParams


@dataclass(frozen=True, eq=False)
class Formation:
    """Graph, offsets and gains of a leader-follower formation.

    Parameters
    ----------
    graph : Digraph
        Follower adjacency ``a_ij`` and pinning ``g_i`` (Assumption 2 checked).
    offsets : (N, 3) array
        ``Delta_i``: follower ``i``'s place relative to the leader [m].
    gains : BacksteppingGains
        K1, K2 of (2.43).
    """

    graph: Digraph
    offsets: np.ndarray
    gains: BacksteppingGains = BacksteppingGains()

    def __post_init__(self) -> None:
        off = np.asarray(self.offsets, dtype=float)
        n = self.graph.n
        if off.shape == (3 * n,):  # the seed writes Delta as one stacked vector (2.36)
            off = off.reshape(n, 3)
        if off.shape != (n, 3):
            raise ShapeError(f"offsets must have shape ({n}, 3) (one Delta_i per follower) or ({3 * n},) "
                             f"stacked as in (2.58); got {np.shape(self.offsets)}")
        if not np.all(np.isfinite(off)):
            raise ShapeError("offsets contain NaN or inf; give finite Delta_i")
        object.__setattr__(self, "offsets", readonly(off))  # a copy: the caller's array stays writable
        self.graph.require_spanning_tree()

    @property
    def n(self) -> int:
        return self.graph.n

    @property
    def node_offsets(self) -> np.ndarray:
        """(N+1, 3): Delta of every node, the leader's being 0."""
        return np.vstack([np.zeros(3), self.offsets])

    def edges(self) -> "Edges":
        return Edges.from_graph(self.graph)


@dataclass(frozen=True, eq=False)
class Edges:
    """Communication links as arrays: link ``e`` carries node ``src[e]``'s state
    to follower node ``dst[e]`` with weight ``w[e]`` (``a_ij`` or ``g_i``)."""

    dst: np.ndarray
    src: np.ndarray
    w: np.ndarray
    n_nodes: int

    @classmethod
    def from_graph(cls, graph: Digraph) -> "Edges":
        A, g = np.asarray(graph.adjacency), np.asarray(graph.pinning)
        dst, src, w = [], [], []
        for i in range(graph.n):
            if g[i] > 0:
                dst.append(i + 1), src.append(0), w.append(g[i])
            for j in np.flatnonzero(A[i] > 0):
                dst.append(i + 1), src.append(j + 1), w.append(A[i, j])
        return cls(np.asarray(dst, int), np.asarray(src, int), np.asarray(w, float), graph.n + 1)

    @property
    def size(self) -> int:
        return int(self.dst.size)

    def scatter(self) -> np.ndarray:
        """(N+1, E) matrix M with ``(M @ v)[i] = sum_{e into i} w_e v_e``."""
        M = np.zeros((self.n_nodes, self.size))
        M[self.dst, np.arange(self.size)] = self.w
        return M

    def weighted_in_degree(self) -> np.ndarray:
        """(N+1,): ``d_i + g_i`` of every node (0 for the leader)."""
        out = np.zeros(self.n_nodes)
        np.add.at(out, self.dst, self.w)
        return out


def consensus_errors_kron(formation: Formation, xi: np.ndarray, V: np.ndarray, xi0: np.ndarray,
                          V0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Global form (2.39)-(2.40): ``e = ((L+G) (x) I_3)(1 (x) xi_0 + Delta - xi)``.

    Parameters
    ----------
    xi, V : (N, 3) arrays  -- follower positions and velocities
    xi0, V0 : (3,) arrays  -- leader position and velocity

    Returns
    -------
    e_p, e_v : (N, 3) arrays
    """
    n = formation.n
    LG3 = np.kron(formation.graph.lg, np.eye(3))
    one = np.ones(n)
    e_p = LG3 @ (np.kron(one, xi0) + formation.offsets.reshape(-1) - np.asarray(xi).reshape(-1))
    e_v = LG3 @ (np.kron(one, V0) - np.asarray(V).reshape(-1))
    return e_p.reshape(n, 3), e_v.reshape(n, 3)


def consensus_errors(formation: Formation, edges: Edges, scatter: np.ndarray, deg: np.ndarray,
                     pos: np.ndarray, vel: np.ndarray, pos_rx: np.ndarray | None = None,
                     vel_rx: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Batched consensus errors of all followers from node states and, per link,
    the values the receiver actually has.

    Parameters
    ----------
    pos, vel : (N+1, 3) arrays
        Node states now (row 0 the leader); each follower's own state is used
        undelayed.
    pos_rx, vel_rx : (E, 3) arrays, optional
        What link ``e`` delivered (delayed / held); default: the senders' current
        states (no delay).

    Returns
    -------
    e_p, e_v : (N, 3) arrays (followers only).
    """
    off = formation.node_offsets
    if pos_rx is None:
        pos_rx, vel_rx = pos[edges.src], vel[edges.src]
    e_p = scatter @ (pos_rx - off[edges.src]) - deg[:, None] * (pos - off)
    e_v = scatter @ vel_rx - deg[:, None] * vel
    return e_p[1:], e_v[1:]


def consensus_errors_agent(i: int, a_row: np.ndarray, g_i: float, xi_i: np.ndarray, V_i: np.ndarray,
                           delta_i: np.ndarray, messages: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]],
                           leader: tuple[np.ndarray, np.ndarray] | None) -> tuple[np.ndarray, np.ndarray]:
    """Consensus errors (2.35) of follower ``i`` (0-based) from what it knows.

    Parameters
    ----------
    a_row : (N,) array -- row i of the adjacency
    messages : {j: (xi_j, V_j, Delta_j)} -- one entry per in-neighbour j (a_ij > 0)
    leader : (xi_0, V_0) or None -- required iff g_i > 0

    Raises
    ------
    GraphError
        If a message from an in-neighbour (or the leader, when pinned) is missing.
    """
    e_p = np.zeros(3)
    e_v = np.zeros(3)
    for j in np.flatnonzero(np.asarray(a_row) > 0):
        if int(j) not in messages:
            raise GraphError(f"follower {i + 1} listens to follower {j + 1} (a_ij > 0) but got no message from it")
        xi_j, V_j, d_j = messages[int(j)]
        e_p += a_row[j] * ((xi_j - d_j) - (xi_i - delta_i))
        e_v += a_row[j] * (V_j - V_i)
    if g_i > 0:
        if leader is None:
            raise GraphError(f"follower {i + 1} is pinned (g_i > 0) but got no leader message")
        e_p += g_i * (leader[0] - (xi_i - delta_i))
        e_v += g_i * (leader[1] - V_i)
    return e_p, e_v


def formation_force(e_p: np.ndarray, e_v: np.ndarray, leader_acc: np.ndarray, gains: BacksteppingGains,
                    params: QuadrotorParams) -> np.ndarray:
    """Desired force (2.43) of each follower, shape (..., 3)."""
    return desired_force(e_p, e_v, np.broadcast_to(leader_acc, np.shape(e_p)).copy(), gains, params)
