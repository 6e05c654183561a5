"""Structure of a pair ``(A0, A1)`` that the fast paths of :mod:`uavgames.delay` use.

Two exact reductions of ``det Delta(s)``, ``Delta(s) = s I - A0 - c(s) A1``
(``c(s) = e^{-s tau}`` retarded, ``(1 - e^{-s tau}) / s`` distributed):

1. **Strongly connected components.**  If a permutation ``P`` makes ``A0``
   and ``A1`` block upper triangular with the same partition (the
   condensation of the directed graph of the pattern ``A0 | A1`` is acyclic),
   then ``det Delta(s) = prod_k det Delta_kk(s)`` over the diagonal blocks:
   the roots (with multiplicity), the imaginary-axis crossings and the
   eigenvalues of ``(j w I - A0)^-1 A1`` are the union of the blocks'.  A
   leader-follower formation with a directed spanning tree splits this way
   into its graph's strongly connected components (one 2 x 2 block per agent
   and axis where the graph is acyclic), and identical blocks are kept once
   with a copy count, so the multiplicity of a repeated (even defective)
   eigenvalue is exact, not a numerical cluster.
2. **Simultaneous Schur triangularisation.**  ``A0 = Q T0 Q^T`` (real Schur);
   if ``T1 = Q^T A1 Q`` is block upper triangular in the same 1 x 1 / 2 x 2
   partition (true when ``A1`` commutes with ``A0`` and the eigenvalues of
   ``A0`` are distinct, e.g. the seed form (2.48) ``A1 = beta A0``, or
   ``A1 = 0``), every diagonal pair with ``T1_kk = alpha I + beta T0_kk``
   reduces to the scalar equation ``s = lam + mu c(s)`` with
   ``mu = alpha + beta lam``.  Eigenvalues of ``A0`` closer than
   ``CLUSTER_RTOL`` (a multiple eigenvalue computed only to ``eps^(1/k)``)
   are merged into one general block, never paired one by one.

:func:`_parts` returns the list of :class:`_Part` s: ``kind = 'pair'`` (closed
form) or ``'general'`` (the collocation / frequency sweep on the block).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from uavgames.delay._common import ComplexArray, FloatArray, _blocks, lowest_in_component

#: Eigenvalues of a block of ``A0`` within ``CLUSTER_RTOL (1 + |lam|)`` of each other are one cluster.
CLUSTER_RTOL = 1e-3
#: ``Q^T A1 Q`` counts as block triangular when its entries below the partition are at most this
#: times ``max(||A1||_F, tiny)``; a diagonal pair commutes when ``||T0 T1 - T1 T0||`` is at most this
#: times ``||T0|| ||T1||``.
TRIANGULAR_RTOL = 1e-11

METHODS = ("auto", "general")


@dataclass
class _Part:
    """One factor of ``det Delta``: the block ``(A0, A1)`` (real, orthogonally similar to a diagonal
    block of the original), ``copies`` of it; for ``kind = 'pair'`` also the eigenvalue pairs
    ``(lam, mu)`` of the 1 x 1 (real) or 2 x 2 (``lam``, ``conj lam``) block."""

    A0: FloatArray
    A1: FloatArray
    copies: int
    kind: str
    lam: ComplexArray = field(default_factory=lambda: np.zeros(0, dtype=complex))
    mu: ComplexArray = field(default_factory=lambda: np.zeros(0, dtype=complex))


def check_method(method: str) -> str:
    from uavgames.errors import ParameterError

    if method not in METHODS:
        raise ParameterError(f"method must be one of {METHODS}, got {method!r}")
    return method


def _parts(A0: FloatArray, A1: FloatArray, method: str = "auto") -> list[_Part]:
    """The factors of ``det Delta``.  ``method='general'``: the connected components only (the
    reference path); ``'auto'``: strongly connected components, then the Schur split of each."""
    if method == "general":
        return [_Part(b.A0, b.A1, b.copies, "general") for b in _blocks(A0, A1)]
    out: list[_Part] = []
    for b in _blocks(A0, A1, strong=True):
        for p in _schur_split(b.A0, b.A1):
            p.copies *= b.copies
            out.append(p)
    return out


def _partition(T: FloatArray) -> list[tuple[int, int]]:
    """(start, stop) of the 1 x 1 / 2 x 2 diagonal blocks of a real quasi-triangular ``T``."""
    n = T.shape[0]
    out, i = [], 0
    while i < n:
        j = i + 2 if i + 1 < n and T[i + 1, i] != 0.0 else i + 1
        out.append((i, j))
        i = j
    return out


def _clusters(ev: list[ComplexArray]) -> list[int]:
    """For each partition block (its eigenvalues ``ev[k]``) the lowest block index it is clustered
    with (single linkage, ``|lam_i - lam_j| <= CLUSTER_RTOL (1 + max |lam|)``)."""
    n = len(ev)
    if n == 0:
        return []
    flat = np.concatenate(ev)
    owner = np.concatenate([[k] * len(e) for k, e in enumerate(ev)]).astype(int)
    d = np.abs(flat[:, None] - flat[None, :])
    tol = CLUSTER_RTOL * (1.0 + np.maximum(np.abs(flat)[:, None], np.abs(flat)[None, :]))
    ii, jj = np.nonzero(np.triu(d <= tol, 1))
    return lowest_in_component(n, owner[ii], owner[jj])


def _schur_split(A0: FloatArray, A1: FloatArray) -> list[_Part]:
    """Split one strongly connected block by the real Schur form of ``A0`` (see the module docstring)."""
    n = A0.shape[0]
    if n == 1:
        return [_Part(A0, A1, 1, "pair", np.array([complex(A0[0, 0])]), np.array([complex(A1[0, 0])]))]
    T0, Q = sla.schur(A0, output="real")
    T1 = Q.T @ A1 @ Q
    parts = _partition(T0)
    scale1 = max(float(np.linalg.norm(A1)), 1e-300)
    mask = np.zeros((n, n), dtype=bool)
    for a, b in parts:
        mask[b:, a:b] = True
    if not np.any(A1 != 0):
        T1 = np.zeros_like(T1)
    elif np.any(np.abs(T1[mask]) > TRIANGULAR_RTOL * scale1):
        return [_Part(A0, A1, 1, "general")]
    ev = [np.linalg.eigvals(T0[a:b, a:b]) for a, b in parts]
    root = _clusters(ev)
    # merge each cluster's whole index range (a coarser partition stays block triangular)
    lo = {}
    hi = {}
    for k, r in enumerate(root):
        lo[r] = min(lo.get(r, k), k)
        hi[r] = max(hi.get(r, k), k)
    ranges: list[tuple[int, int]] = []
    k = 0
    while k < len(parts):
        end = hi[root[k]]
        j = k
        while j <= end:
            end = max(end, hi[root[j]])
            j += 1
        ranges.append((k, end))
        k = end + 1
    out: list[_Part] = []
    for k0, k1 in ranges:
        a, b = parts[k0][0], parts[k1][1]
        t0, t1 = T0[a:b, a:b], T1[a:b, a:b]
        pair = _pair_of(t0, t1) if k0 == k1 else None
        if pair is None:
            out.append(_Part(t0.copy(), t1.copy(), 1, "general"))
        else:
            out.append(_Part(t0.copy(), t1.copy(), 1, "pair", *pair))
    return out


def _pair_of(t0: FloatArray, t1: FloatArray) -> tuple[ComplexArray, ComplexArray] | None:
    """``(lam, mu)`` of a commuting 1 x 1 / 2 x 2 diagonal pair, or None (not commuting, or a 2 x 2
    whose eigenvalues are a cluster)."""
    if t0.shape[0] == 1:
        return np.array([complex(t0[0, 0])]), np.array([complex(t1[0, 0])])
    n0, n1 = float(np.linalg.norm(t0)), float(np.linalg.norm(t1))
    if np.linalg.norm(t0 @ t1 - t1 @ t0) > TRIANGULAR_RTOL * max(n0 * n1, 1e-300):
        return None
    ev = np.linalg.eigvals(t0)
    lam = complex(ev[0]) if ev[0].imag > 0 else complex(ev[1])
    if abs(lam.imag) <= CLUSTER_RTOL * (1.0 + abs(lam)) or lam.imag <= 0:
        return None
    # t1 = alpha I + beta t0 (t0 has distinct eigenvalues, so its commutant is {alpha I + beta t0})
    Mx = np.stack([np.eye(2).ravel(), t0.ravel()], axis=1)
    coef, *_ = np.linalg.lstsq(Mx, t1.ravel(), rcond=None)
    alpha, beta = float(coef[0]), float(coef[1])
    if np.linalg.norm(alpha * np.eye(2) + beta * t0 - t1) > TRIANGULAR_RTOL * max(n1, 1e-300) * 10:
        return None
    mu = alpha + beta * lam
    return np.array([lam, lam.conjugate()]), np.array([mu, mu.conjugate()])


# =============================================================================
# exact norms / singular values / abscissa from the block structure
# =============================================================================
def _components(A: FloatArray, strong: bool) -> list[NDArray[np.int64]]:
    ncomp, labels = connected_components(csr_matrix(A != 0), directed=strong,
                                         connection="strong" if strong else "weak")
    return [np.flatnonzero(labels == c) for c in range(ncomp)]


_NORM_CACHE: dict[tuple, float] = {}


def _norm2(A: FloatArray) -> float:
    """``||A||_2``, the largest over the decoupled diagonal blocks (exact: block diagonal).

    Blocks above 128 rows: the largest singular value by Lanczos on the sparse block
    (``scipy.sparse.linalg.svds``, to rounding; a dense SVD if it fails).  The last few results
    are cached by the bytes of ``A`` (one analysis asks for the same norms many times).
    """
    if A.shape[0] <= 64:
        return float(np.linalg.norm(A, 2))
    key = (A.shape, hashlib.blake2b(np.ascontiguousarray(A).tobytes(), digest_size=16).digest())
    if key in _NORM_CACHE:
        return _NORM_CACHE[key]
    best = 0.0
    for idx in _components((A != 0) | (A.T != 0), strong=False):
        best = max(best, _block_norm2(A[np.ix_(idx, idx)]))
    if len(_NORM_CACHE) > 16:
        _NORM_CACHE.clear()
    _NORM_CACHE[key] = best
    return best


def _block_norm2(B: FloatArray) -> float:
    if B.shape[0] > 128 and np.count_nonzero(B) < 0.2 * B.size:
        try:
            from scipy.sparse.linalg import svds

            v = svds(csr_matrix(B), k=1, tol=0, return_singular_vectors=False, random_state=0)
            if np.all(np.isfinite(v)):
                return float(v[0])
        except Exception:  # noqa: BLE001 - ARPACK not converged: the dense SVD below
            pass
    return float(np.linalg.norm(B, 2))


def _sigma_min(A: FloatArray) -> float:
    """Smallest singular value, the smallest over the decoupled diagonal blocks (exact; cached
    as :func:`_norm2`)."""
    if A.shape[0] <= 64:
        return float(np.linalg.svd(A, compute_uv=False)[-1])
    key = ("min", A.shape, hashlib.blake2b(np.ascontiguousarray(A).tobytes(), digest_size=16).digest())
    if key not in _NORM_CACHE:
        if len(_NORM_CACHE) > 16:
            _NORM_CACHE.clear()
        _NORM_CACHE[key] = min(float(np.linalg.svd(A[np.ix_(i, i)], compute_uv=False)[-1])
                               for i in _components((A != 0) | (A.T != 0), strong=False))
    return _NORM_CACHE[key]


def _abscissa(A: FloatArray) -> float:
    """Largest real part of the eigenvalues: the largest over the strongly connected diagonal
    blocks (exact: block triangular after a permutation)."""
    if A.size == 0:
        return -math.inf
    if A.shape[0] <= 64:
        return float(np.max(np.linalg.eigvals(A).real))
    return max(float(np.max(np.linalg.eigvals(A[np.ix_(i, i)]).real)) for i in _components(A, strong=True))
