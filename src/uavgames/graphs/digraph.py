"""Leader-follower communication digraphs (seed section 2.1.2, eq. 2.7).

Convention
----------
* Followers are numbered ``1..N`` in the seed and ``0..N-1`` in arrays.
* Adjacency ``A = [a_ij]`` (N x N): ``a_ij > 0`` iff there is an edge **from
  follower j to follower i** (i receives information from j); ``a_ii = 0``.
* In-degree ``d_i = sum_j a_ij`` (row sums), ``D = diag(d)``, Laplacian
  ``L = D - A``.
* The leader is node ``0`` in graph language.  Follower ``i`` receives from it
  with pinning gain ``g_i >= 0`` (``g_i > 0`` iff edge leader -> i);
  ``G = diag(g)``.
* Assumption 2: the augmented graph has a spanning tree rooted at the leader,
  i.e. a directed path from the leader to every follower.  Equivalently,
  ``L + G`` is a nonsingular M-matrix (all eigenvalues in the open right half
  plane); otherwise ``L + G`` has an eigenvalue at 0.

In :meth:`Digraph.to_networkx` the leader is node ``0`` and follower ``i``
(1-based) is node ``i``; edges carry the attribute ``'weight'``.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from dataclasses import dataclass

import networkx as nx
import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavgames.core.arrays import readonly
from uavgames.errors import GraphError

__all__ = [
    "random_spanning_digraph",
    "Digraph",
    "check_spanning_tree",
    "require_spanning_tree",
    "unreachable_followers",
    "is_z_matrix",
    "is_m_matrix",
]

FloatArray = NDArray[np.float64]


def _fmt_followers(idx: Sequence[int]) -> str:
    """1-based names of 0-based follower indices: 'follower 3' / 'followers 2, 3'."""
    names = [str(i + 1) for i in idx]
    return ("follower " if len(names) == 1 else "followers ") + ", ".join(names)


@dataclass(frozen=True, eq=False)
class Digraph:
    """Weighted leader-follower digraph ``(A, g)``.

    Parameters
    ----------
    adjacency : array_like, shape (N, N)
        ``a_ij >= 0`` is the weight of the edge from follower ``j`` to
        follower ``i`` (i listens to j); zero diagonal.
    pinning : array_like, shape (N,)
        Pinning gains ``g_i >= 0`` (edge weight from the leader to follower i).

    Raises
    ------
    GraphError
        Non-square, non-finite or negative adjacency, nonzero diagonal, or a
        pinning vector of the wrong length / with negative or non-finite entries.

    Examples
    --------
    The chain of seed eq. (2.59): leader -> 1 -> 2 -> 3.

    >>> g = Digraph([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [1, 0, 0])
    >>> g.has_spanning_tree_from_leader()
    True
    """

    adjacency: FloatArray
    pinning: FloatArray

    def __post_init__(self) -> None:
        try:
            A = np.asarray(self.adjacency, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise GraphError(f"adjacency must be a numeric N x N matrix ({exc}).") from exc
        if A.ndim != 2 or A.shape[0] != A.shape[1]:
            raise GraphError(
                f"adjacency must be a square N x N matrix (N followers) but has shape {A.shape}; "
                "pass a_ij = weight of the edge from follower j to follower i."
            )
        if A.shape[0] == 0:
            raise GraphError("the graph has no followers; pass an adjacency matrix with N >= 1.")
        if not np.all(np.isfinite(A)):
            i, j = np.argwhere(~np.isfinite(A))[0]
            raise GraphError(f"adjacency entry a_{i + 1}{j + 1} is not finite; use finite weights (0 = no edge).")
        if np.any(A < 0):
            i, j = np.argwhere(A < 0)[0]
            raise GraphError(
                f"adjacency entry a_{i + 1}{j + 1} = {A[i, j]:g} is negative; edge weights must be >= 0 "
                "(0 = no edge)."
            )
        if np.any(np.diag(A) != 0):
            i = int(np.flatnonzero(np.diag(A) != 0)[0])
            raise GraphError(
                f"adjacency has a self-loop at follower {i + 1} (a_{i + 1}{i + 1} = {A[i, i]:g}); "
                "set the diagonal to zero."
            )
        N = A.shape[0]
        try:
            g = np.asarray(self.pinning, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise GraphError(f"pinning must be a numeric vector of length N ({exc}).") from exc
        if g.ndim == 2 and g.shape[0] == g.shape[1] == N and np.count_nonzero(g - np.diag(np.diag(g))) == 0:
            g = np.diag(g)  # accept G = diag(g) as well
        if g.ndim != 1 or g.shape[0] != N:
            raise GraphError(
                f"pinning must be a vector of length N = {N} (one gain g_i per follower) but has shape "
                f"{g.shape}; pass g with g_i > 0 for followers that hear the leader, 0 otherwise."
            )
        if not np.all(np.isfinite(g)):
            i = int(np.flatnonzero(~np.isfinite(g))[0])
            raise GraphError(f"pinning gain g_{i + 1} is not finite; use a finite gain >= 0.")
        if np.any(g < 0):
            i = int(np.flatnonzero(g < 0)[0])
            raise GraphError(f"pinning gain g_{i + 1} = {g[i]:g} is negative; pinning gains must be >= 0.")
        object.__setattr__(self, "adjacency", readonly(A))
        object.__setattr__(self, "pinning", readonly(g))

    # ------------------------------------------------------------------ basics
    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Digraph):
            return NotImplemented
        return bool(np.array_equal(self.adjacency, other.adjacency) and np.array_equal(self.pinning, other.pinning))

    def __hash__(self) -> int:
        return hash((self.adjacency.shape, self.adjacency.tobytes(), self.pinning.tobytes()))

    def __repr__(self) -> str:
        return f"Digraph(adjacency={self.adjacency.tolist()!r}, pinning={self.pinning.tolist()!r})"

    @property
    def n(self) -> int:
        """Number of followers ``N``."""
        return int(self.adjacency.shape[0])

    @property
    def in_degree(self) -> FloatArray:
        """In-degrees ``d_i = sum_j a_ij`` (row sums), shape (N,)."""
        return self.adjacency.sum(axis=1)

    @property
    def degree_matrix(self) -> FloatArray:
        """``D = diag(d)``, shape (N, N)."""
        return np.diag(self.in_degree)

    @property
    def laplacian(self) -> FloatArray:
        """Graph Laplacian ``L = D - A``, shape (N, N); rows sum to zero."""
        return self.degree_matrix - self.adjacency

    @property
    def pinning_matrix(self) -> FloatArray:
        """``G = diag(g)``, shape (N, N)."""
        return np.diag(self.pinning)

    @property
    def lg(self) -> FloatArray:
        """``L + G``, shape (N, N); a nonsingular M-matrix iff Assumption 2 holds."""
        return self.laplacian + self.pinning_matrix

    @property
    def is_undirected(self) -> bool:
        """True if the follower graph is undirected (``A`` symmetric)."""
        return bool(np.array_equal(self.adjacency, self.adjacency.T))

    @property
    def pinned(self) -> tuple[int, ...]:
        """0-based indices of the followers with ``g_i > 0``."""
        return tuple(int(i) for i in np.flatnonzero(self.pinning > 0))

    # ------------------------------------------------------------- networkx
    def to_networkx(self) -> nx.DiGraph:
        """The augmented digraph as a :class:`networkx.DiGraph`.

        Node ``0`` is the leader, node ``i`` (``1..N``) is follower ``i``.  An
        edge ``j -> i`` with ``weight = a_ij`` exists for every ``a_ij > 0``
        and ``0 -> i`` with ``weight = g_i`` for every ``g_i > 0``.  The graph
        attribute ``leader`` is ``0``.
        """
        G = nx.DiGraph(leader=0)
        G.add_node(0, role="leader")
        G.add_nodes_from(range(1, self.n + 1), role="follower")
        rows, cols = np.nonzero(self.adjacency)
        G.add_weighted_edges_from(
            (int(j) + 1, int(i) + 1, float(self.adjacency[i, j])) for i, j in zip(rows, cols)
        )
        G.add_weighted_edges_from((0, i + 1, float(self.pinning[i])) for i in self.pinned)
        return G

    @classmethod
    def from_networkx(
        cls,
        G: nx.DiGraph,
        leader: Hashable = 0,
        followers: Sequence[Hashable] | None = None,
        weight: str = "weight",
    ) -> Digraph:
        """Build a :class:`Digraph` from a networkx digraph containing the leader.

        Parameters
        ----------
        G : networkx.DiGraph
            Directed graph; an edge ``u -> v`` means ``v`` receives from ``u``.
            Missing ``weight`` attributes count as 1.
        leader : hashable, default 0
            The leader node.
        followers : sequence of hashable, optional
            Follower order (array index ``k`` is ``followers[k]``).  Default:
            the other nodes sorted (insertion order if they are not sortable).
        weight : str, default 'weight'
            Edge attribute holding the weight.

        Raises
        ------
        GraphError
            ``G`` is undirected, lacks the leader, has an edge into the
            leader, a self-loop, or ``followers`` does not list exactly the
            non-leader nodes.
        """
        if not isinstance(G, nx.DiGraph) or not G.is_directed():
            raise GraphError("from_networkx needs a networkx.DiGraph; convert with G.to_directed() first.")
        if G.is_multigraph():
            raise GraphError("multigraphs are not supported; merge parallel edges into one weighted edge.")
        if leader not in G:
            raise GraphError(f"the leader node {leader!r} is not in the graph; pass leader=<its label>.")
        others = [v for v in G.nodes if v != leader]
        if followers is None:
            try:
                order = sorted(others)
            except TypeError:
                order = others
        else:
            order = list(followers)
            if len(set(order)) != len(order) or set(order) != set(others):
                raise GraphError(
                    "followers must list every non-leader node exactly once; "
                    f"graph has {sorted(map(repr, others))}, got {list(map(repr, order))}."
                )
        if not order:
            raise GraphError("the graph has only the leader; add at least one follower node.")
        index = {v: k for k, v in enumerate(order)}
        N = len(order)
        A = np.zeros((N, N))
        g = np.zeros(N)
        for u, v, data in G.edges(data=True):
            w = data.get(weight, 1.0)
            if v == leader:
                raise GraphError(
                    f"edge {u!r} -> leader {leader!r}: the leader receives no information; remove that edge."
                )
            if u == v:
                raise GraphError(f"self-loop at node {u!r}; remove it (a_ii must be 0).")
            if u == leader:
                g[index[v]] = w
            else:
                A[index[v], index[u]] = w
        return cls(A, g)

    # --------------------------------------------------------- Assumption 2
    def unreachable_followers(self) -> tuple[int, ...]:
        """0-based indices of followers with no directed path from the leader."""
        G = self.to_networkx()
        reach = nx.descendants(G, 0)
        return tuple(i for i in range(self.n) if (i + 1) not in reach)

    def has_spanning_tree_from_leader(self) -> bool:
        """Assumption 2: a directed path from the leader to every follower."""
        return not self.unreachable_followers()

    def require_spanning_tree(self) -> Digraph:
        """Return ``self`` if Assumption 2 holds, else raise :class:`GraphError` naming the unreachable followers."""
        bad = self.unreachable_followers()
        if bad:
            who = _fmt_followers(bad)
            verb = "is" if len(bad) == 1 else "are"
            each = "" if len(bad) == 1 else "for each of them, "
            raise GraphError(
                f"Assumption 2 fails: {who} {verb} not reachable from the leader (no directed path "
                f"leader -> ... -> follower, so there is no spanning tree rooted at the leader and L + G "
                f"is singular); {each}add an edge into it from a reachable node or pin it to the leader "
                f"(g_i > 0)."
            )
        return self


def unreachable_followers(graph: Digraph) -> tuple[int, ...]:
    """0-based indices of the followers not reachable from the leader."""
    return graph.unreachable_followers()


def check_spanning_tree(graph: Digraph) -> bool:
    """True if ``graph`` has a spanning tree rooted at the leader (Assumption 2)."""
    return graph.has_spanning_tree_from_leader()


def require_spanning_tree(graph: Digraph) -> Digraph:
    """Raise :class:`GraphError` naming the unreachable follower(s) unless Assumption 2 holds.

    Returns
    -------
    Digraph
        ``graph`` itself, for chaining.
    """
    return graph.require_spanning_tree()


# ---------------------------------------------------------------- M-matrices
def random_spanning_digraph(n: int, rng: np.random.Generator, extra: int | None = None) -> Digraph:
    """A random leader-follower graph with a spanning tree (Assumption 2): each follower ``i`` picks its parent
    uniformly among the leader and followers ``0..i-1`` (pinned when it picks the leader), then ``extra``
    (default ``n // 3``) random follower edges are added, which may close cycles.  Used by the benchmarks."""
    A, g = np.zeros((n, n)), np.zeros(n)
    for i in range(n):
        p = int(rng.integers(-1, i)) if i > 0 else -1
        if p < 0:
            g[i] = 1.0
        else:
            A[i, p] = 1.0
    for _ in range(n // 3 if extra is None else extra):
        i, j = rng.choice(n, size=2, replace=False)
        A[i, j] = 1.0
    return require_spanning_tree(Digraph(A, g))


def _square(M: ArrayLike) -> FloatArray:
    arr = np.asarray(M, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[0] != arr.shape[1]:
        raise GraphError(f"expected a square matrix, got shape {arr.shape}.")
    if not np.all(np.isfinite(arr)):
        raise GraphError("matrix contains NaN or infinity; pass finite entries.")
    return arr


def is_z_matrix(M: ArrayLike, tol: float = 0.0) -> bool:
    """True if every off-diagonal entry of the square ``M`` is ``<= tol``."""
    arr = _square(M)
    off = arr - np.diag(np.diag(arr))
    return bool(np.all(off <= tol))


def is_m_matrix(M: ArrayLike, nonsingular: bool = True, tol: float = 1e-10) -> bool:
    """M-matrix test via the eigenvalue characterisation.

    A Z-matrix is a (possibly singular) M-matrix iff all its eigenvalues have
    nonnegative real part, and a nonsingular M-matrix iff all have positive
    real part.

    Parameters
    ----------
    M : array_like, shape (n, n)
    nonsingular : bool, default True
        Require ``Re lambda > tol * s`` (nonsingular M-matrix); otherwise
        ``Re lambda >= -tol * s`` (singular allowed), where
        ``s = max(1, ||M||_2)``.
    tol : float, default 1e-10
        Relative tolerance.

    Returns
    -------
    bool
    """
    arr = _square(M)
    if not is_z_matrix(arr):
        return False
    if arr.size == 0:
        return True
    s = max(1.0, float(np.linalg.norm(arr, 2)))
    re = np.linalg.eigvals(arr).real
    if nonsingular:
        return bool(np.all(re > tol * s))
    return bool(np.all(re >= -tol * s))
