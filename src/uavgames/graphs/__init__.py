"""Leader-follower communication graphs (seed section 2.1.2).

``a_ij > 0`` iff follower i receives from follower j; the leader is node 0
and pins follower i with gain ``g_i >= 0``.  See :mod:`uavgames.graphs.digraph`.
"""

from __future__ import annotations

from uavgames.graphs.digraph import (
    Digraph,
    check_spanning_tree,
    is_m_matrix,
    is_z_matrix,
    random_spanning_digraph,
    require_spanning_tree,
    unreachable_followers,
)

__all__ = [
    "Digraph",
    "random_spanning_digraph",
    "check_spanning_tree",
    "require_spanning_tree",
    "unreachable_followers",
    "is_z_matrix",
    "is_m_matrix",
]
