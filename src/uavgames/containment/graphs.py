"""Graphs of the multi-leader / multi-follower game (seed section 5.1.1, Assumption 9, Remarks 17-18).

Convention (arrays are 0-based, the seed's nodes 1-based):

* ``follower_adjacency`` ``A^f`` (N x N): ``a_ik > 0`` when follower ``i`` listens to follower ``k``
  (an edge ``k -> i``); ``a_ii = 0``.  ``L^f = D^f - A^f`` with ``D^f = diag(row sums)``.
* ``leader_pinning`` ``G`` (N x M): ``g_ij > 0`` when follower ``i`` listens to leader ``j``;
  ``G_j^b = diag(G[:, j])``.
* ``psi_j = L^f / M + G_j^b`` (5.5) and their sum ``H = sum_j psi_j = L^f + diag(G 1_M)``, the
  pinned Laplacian of Lemmas 3-4.

A follower is *well-informed* when it listens to every leader, *uninformed* when it listens to none
(Definition 4).  Assumption 9: every follower is one or the other; ``G^f`` is acyclic; no
uninformed follower talks to a well-informed one; every uninformed follower is reached by a
directed path from a well-informed one.

Remark 17 says that ``H`` is then a *simple* (diagonalisable) matrix.  That is not true in
general: :func:`diagonalisability` counts the geometric multiplicity of each eigenvalue, and the
seed's own graph (5.56) gives ``H`` a 2 x 2 Jordan block (docs/seed-notes.md, C2).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import networkx as nx
import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavgames.core.arrays import readonly
from uavgames.errors import GraphError
from uavgames.graphs.digraph import is_m_matrix

__all__ = ["ContainmentGraph", "Diagonalisability", "diagonalisability", "seed_graph", "random_graph"]

FloatArray = NDArray[np.float64]


def _nodes(idx) -> str:
    """1-based follower list for messages."""
    return ", ".join(str(int(i) + 1) for i in idx)


@dataclass(frozen=True)
class Diagonalisability:
    """Eigenvalues of a matrix grouped into clusters: algebraic vs geometric multiplicity."""

    eigenvalues: tuple[complex, ...]  #: one per cluster
    algebraic: tuple[int, ...]
    geometric: tuple[int, ...]

    @property
    def diagonalisable(self) -> bool:
        return self.algebraic == self.geometric

    @property
    def real(self) -> bool:
        return all(abs(e.imag) <= 1e-9 * max(1.0, abs(e)) for e in self.eigenvalues)

    def to_dict(self) -> dict:
        return {"eigenvalues": [float(e.real) if self.real else [e.real, e.imag] for e in self.eigenvalues],
                "algebraic_multiplicity": list(self.algebraic), "geometric_multiplicity": list(self.geometric),
                "diagonalisable": self.diagonalisable}


def diagonalisability(M: ArrayLike, tol: float = 1e-8) -> Diagonalisability:
    """Semi-simplicity (Definition 3) of a square matrix, numerically.

    Eigenvalues closer than ``tol * max(1, ||M||)`` form one cluster (its size is the algebraic
    multiplicity); the geometric multiplicity is ``n - rank(M - lambda I)`` with the rank counted
    by singular values above ``sqrt(tol) * max(1, ||M||)`` (a Jordan block of size ``k`` moves
    computed eigenvalues by about ``eps^(1/k)``, so the cluster tolerance is ``sqrt`` of it too).
    """
    M = np.asarray(M, float)
    n = M.shape[0]
    scale = max(1.0, float(np.linalg.norm(M, 2)))
    lam = np.linalg.eigvals(M)
    ctol = np.sqrt(tol) * scale
    clusters: list[list[complex]] = []
    for e in sorted(lam, key=lambda z: (z.real, z.imag)):
        for c in clusters:
            if abs(e - np.mean(c)) <= ctol:
                c.append(e)
                break
        else:
            clusters.append([e])
    eigs, alg, geo = [], [], []
    for c in clusters:
        mu = complex(np.mean(c))
        s = np.linalg.svd(M - mu * np.eye(n), compute_uv=False)
        rank = int(np.sum(s > np.sqrt(tol) * scale))
        eigs.append(mu)
        alg.append(len(c))
        geo.append(n - rank)
    return Diagonalisability(tuple(eigs), tuple(alg), tuple(geo))


@dataclass(frozen=True, eq=False)
class ContainmentGraph:
    """Follower digraph ``G^f`` and bipartite leader graph ``G^b`` (see the module doc).

    Construction checks shapes, finiteness, signs and the diagonal; :meth:`require_assumption9`
    checks Assumption 9 with messages that name the offending followers.
    """

    follower_adjacency: FloatArray
    leader_pinning: FloatArray

    def __post_init__(self) -> None:
        A = np.asarray(self.follower_adjacency, dtype=float)
        G = np.asarray(self.leader_pinning, dtype=float)
        if A.ndim != 2 or A.shape[0] != A.shape[1] or A.shape[0] == 0:
            raise GraphError(f"graph.follower_adjacency must be a square N x N matrix (N >= 1 followers); got "
                             f"shape {A.shape}")
        n = A.shape[0]
        if G.ndim != 2 or G.shape[0] != n or G.shape[1] == 0:
            raise GraphError(f"graph.leader_pinning must be N x M (N = {n} followers, M >= 1 leaders: entry i, j "
                             f"> 0 when follower i listens to leader j); got shape {G.shape}")
        for name, X in (("follower_adjacency", A), ("leader_pinning", G)):
            if not np.all(np.isfinite(X)):
                raise GraphError(f"graph.{name} has NaN or infinite entries; give finite weights >= 0")
            if np.any(X < 0):
                i, j = np.argwhere(X < 0)[0]
                raise GraphError(f"graph.{name}[{i}][{j}] = {X[i, j]:g} < 0; weights must be >= 0 (seed 5.1.1)")
        if np.any(np.diag(A) != 0):
            i = int(np.flatnonzero(np.diag(A))[0])
            raise GraphError(f"graph.follower_adjacency has a self loop at follower {i + 1} (a_ii = {A[i, i]:g}); "
                             "set the diagonal to 0 (seed 5.1.1)")
        object.__setattr__(self, "follower_adjacency", readonly(A))
        object.__setattr__(self, "leader_pinning", readonly(G))

    # ------------------------------------------------------------------ matrices
    @property
    def n_followers(self) -> int:
        return self.follower_adjacency.shape[0]

    @property
    def n_leaders(self) -> int:
        return self.leader_pinning.shape[1]

    @cached_property
    def laplacian(self) -> FloatArray:
        """``L^f = D^f - A^f``."""
        A = self.follower_adjacency
        return readonly(np.diag(A.sum(axis=1)) - A)

    def psi(self, j: int) -> FloatArray:
        """``psi_j = L^f / M + G_j^b`` (5.5), leader ``j`` 0-based."""
        return readonly(self.laplacian / self.n_leaders + np.diag(self.leader_pinning[:, j]))

    @cached_property
    def pinned_laplacian(self) -> FloatArray:
        """``H = sum_j psi_j = L^f + diag(sum_j g_ij)``."""
        return readonly(self.laplacian + np.diag(self.leader_pinning.sum(axis=1)))

    @cached_property
    def well_informed(self) -> tuple[int, ...]:
        return tuple(int(i) for i in np.flatnonzero(np.all(self.leader_pinning > 0, axis=1)))

    @cached_property
    def uninformed(self) -> tuple[int, ...]:
        return tuple(int(i) for i in np.flatnonzero(np.all(self.leader_pinning == 0, axis=1)))

    def to_networkx(self) -> nx.DiGraph:
        """Followers ``0..N-1``; edge ``k -> i`` with ``weight = a_ik`` when ``i`` listens to ``k``."""
        g = nx.DiGraph()
        g.add_nodes_from(range(self.n_followers))
        for i, k in np.argwhere(self.follower_adjacency > 0):
            g.add_edge(int(k), int(i), weight=float(self.follower_adjacency[i, k]))
        return g

    # --------------------------------------------------------------- Assumption 9
    def assumption9_violations(self) -> list[str]:
        """Every way the graph breaks Assumption 9, one sentence each (empty when it holds)."""
        out: list[str] = []
        partial = [i for i in range(self.n_followers) if i not in self.well_informed and i not in self.uninformed]
        if partial:
            out.append(f"follower(s) {_nodes(partial)} listen to some leaders but not all; pin each follower to "
                       f"every leader (well-informed) or to none (uninformed) in graph.leader_pinning")
        if not self.well_informed:
            out.append("no follower is well-informed (pinned to every leader); pin at least one follower to all "
                       "leaders in graph.leader_pinning")
        g = self.to_networkx()
        try:
            cycle = nx.find_cycle(g)
            nodes = [e[0] for e in cycle]
            out.append(f"the follower graph has a cycle through followers {_nodes(nodes)}; G^f must be acyclic: "
                       f"remove one of its edges from graph.follower_adjacency")
        except nx.NetworkXNoCycle:
            pass
        wi = set(self.well_informed)
        back = sorted({(int(i), int(k)) for i, k in np.argwhere(self.follower_adjacency > 0)
                       if i in wi and k in self.uninformed})
        if back:
            pairs = ", ".join(f"{i + 1} <- {k + 1}" for i, k in back)
            out.append(f"well-informed follower(s) listen to uninformed ones ({pairs}); set those entries of "
                       f"graph.follower_adjacency to 0")
        if wi:
            reached = set(wi)
            for k in wi:
                reached |= nx.descendants(g, k)
            lost = [i for i in self.uninformed if i not in reached]
            if lost:
                out.append(f"uninformed follower(s) {_nodes(lost)} have no directed path from a well-informed "
                           f"follower; add an edge to them in graph.follower_adjacency")
        return out

    @property
    def assumption9(self) -> bool:
        return not self.assumption9_violations()

    def require_assumption9(self) -> "ContainmentGraph":
        bad = self.assumption9_violations()
        if bad:
            raise GraphError("Assumption 9 (seed 5.1.2) does not hold: " + "; ".join(bad) + ".")
        return self

    # ------------------------------------------------------------ Remarks 17-18
    def remark_facts(self) -> dict:
        """Remarks 17-18 checked numerically: each ``psi_j`` and ``H`` a nonsingular M-matrix, their
        inverses non-negative, ``H``'s eigenvalues real and positive, and whether ``H`` is
        diagonalisable (Remark 17 claims it; it often is not)."""
        H = self.pinned_laplacian
        psis = [self.psi(j) for j in range(self.n_leaders)]
        tol = 1e-12 * max(1.0, float(np.linalg.norm(H, 2)))

        def nonneg_inverse(X):
            try:
                return bool(np.all(np.linalg.inv(X) >= -tol * max(1.0, np.linalg.cond(X))))
            except np.linalg.LinAlgError:
                return False

        d = diagonalisability(H)
        eig = np.linalg.eigvals(H)
        return {
            "psi_nonsingular_m_matrix": [bool(is_m_matrix(p)) for p in psis],
            "psi_inverse_nonnegative": [nonneg_inverse(p) for p in psis],
            "pinned_laplacian_nonsingular_m_matrix": bool(is_m_matrix(H)),
            "pinned_laplacian_inverse_nonnegative": nonneg_inverse(H),
            "pinned_laplacian_eigs_real_positive": bool(np.all(np.abs(eig.imag) <= 1e-9 * max(1.0, np.abs(eig).max()))
                                                       and np.all(eig.real > 0)),
            "pinned_laplacian_diagonalisable": d.diagonalisable,
            "pinned_laplacian_spectrum": d.to_dict(),
        }

    def node_lambdas(self) -> FloatArray:
        """The eigenvalue of ``H`` that belongs to each follower.

        ``G^f`` acyclic makes ``H`` triangular in a topological order, so its eigenvalues are its
        diagonal entries ``h_ii = d_i + sum_j g_ij``, one per follower: the ``lambda_i`` of the local
        games (5.14)-(5.22) (the seed lists eigenvalues without saying which follower each belongs
        to).  Needs an acyclic graph.
        """
        if not nx.is_directed_acyclic_graph(self.to_networkx()):
            raise GraphError("lambda_i per follower needs an acyclic follower graph (Assumption 9)")
        return readonly(np.diag(self.pinned_laplacian).copy())


def seed_graph() -> ContainmentGraph:
    """The graph (5.56) of section 5.4: 4 followers, 3 leaders, follower 1 well-informed."""
    A = np.array([[0, 0, 0, 0], [1, 0, 0, 0], [0, 1, 0, 0], [1, 0, 1, 0]], float)
    G = np.zeros((4, 3))
    G[0] = 1.0
    return ContainmentGraph(A, G)


def random_graph(n_followers: int, n_leaders: int, rng: np.random.Generator, *, n_informed: int | None = None,
                 p_edge: float = 0.3, weighted: bool = True) -> ContainmentGraph:
    """A random graph that satisfies Assumption 9.

    Followers ``0..W-1`` are well-informed (``W = n_informed``, default about a quarter, at least 1),
    pinned to every leader; the rest are uninformed.  Edges go only from lower to higher index (so
    ``G^f`` is acyclic and no uninformed follower talks to a well-informed one); every uninformed
    follower gets at least one in-edge from a lower index, which gives the path from a well-informed
    follower; further edges appear with probability ``p_edge``.  Weights are uniform in [0.5, 2]
    (``weighted``) or 1.  Follower labels are then shuffled, so the matrices are not triangular.
    """
    N, M = int(n_followers), int(n_leaders)
    W = max(1, N // 4) if n_informed is None else int(n_informed)
    if not 1 <= W <= N:
        raise GraphError(f"n_informed must be between 1 and {N}; got {W}")

    def weight(size=None):
        return rng.uniform(0.5, 2.0, size) if weighted else np.ones(size)

    A = np.zeros((N, N))
    for i in range(W, N):
        A[i, rng.integers(0, i)] = weight()
        extra = rng.random(i) < p_edge
        A[i, :i] = np.where(extra & (A[i, :i] == 0), weight(i), A[i, :i])
    for i in range(1, W):  # well-informed followers may listen to earlier well-informed ones
        extra = rng.random(i) < p_edge
        A[i, :i] = np.where(extra, weight(i), 0.0)
    G = np.zeros((N, M))
    G[:W] = weight((W, M))
    perm = rng.permutation(N)
    return ContainmentGraph(A[np.ix_(perm, perm)], G[perm])
