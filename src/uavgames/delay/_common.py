"""What every module of :mod:`uavgames.delay` shares: array types, constants,
the one delay validator :func:`validate_tau`, input checks of ``(A0, A1)``,
the root ordering and the split into decoupled diagonal blocks.

Only :func:`validate_tau` is public (re-exported by :mod:`uavgames.delay`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from uavgames.errors import DelayError, NotFiniteError, ShapeError
from uavgames.linalg.checks import as_matrix, as_square

__all__ = ["validate_tau"]

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

_EPS = np.finfo(float).eps


# =============================================================================
# input checks
# =============================================================================

def _one_float(value: Any, not_a_number: Exception, not_scalar: str) -> float:
    """``value`` as one float; raise ``not_a_number`` if it is no number, a ShapeError
    (``not_scalar`` formatted with ``shape``) if it holds more or fewer than one."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise not_a_number from exc
    if arr.size != 1:
        raise ShapeError(not_scalar.format(shape=arr.shape))
    return float(arr.reshape(()))


def validate_tau(tau: Any, name: str = "tau") -> float:
    """Check one time delay and return it as a float.

    Parameters
    ----------
    tau : scalar (or anything of size 1)
        Delay in seconds.
    name : str, default "tau"
        Used in the error messages.

    Returns
    -------
    float
        ``tau``, finite and ``>= 0``.

    Raises
    ------
    DelayError
        ``tau`` is not a number, NaN, infinite or negative.
    ShapeError
        ``tau`` holds more (or fewer) than one value.
    """
    t = _one_float(tau, DelayError(f"{name} must be a number of seconds, got {tau!r}; pass a finite value >= 0."),
                   f"{name} must be a scalar delay, got an array with shape {{shape}}; pass one value.")
    if math.isnan(t):
        raise DelayError(f"{name} is NaN; pass a finite delay >= 0 in seconds.")
    if math.isinf(t):
        raise DelayError(
            f"{name} is infinite; pass a finite delay >= 0 (use delay_margin to ask whether every delay is stable)."
        )
    if t < 0:
        raise DelayError(f"{name} = {t:g} s is negative; delays must be >= 0 (a negative delay would be a prediction).")
    return t


def _as_real_scalar(name: str, value: Any) -> float:
    v = _one_float(value, ShapeError(f"{name} must be a real number, got {value!r}."),
                   f"{name} must be a scalar, got an array with shape {{shape}}.")
    if not math.isfinite(v):
        raise NotFiniteError(f"{name} must be finite, got {v}; pass a finite number.")
    return v


def _pair(A0: ArrayLike, A1: ArrayLike) -> tuple[FloatArray, FloatArray]:
    A0 = as_square("A0", A0)
    n = A0.shape[0]
    if n == 0:
        raise ShapeError("A0 is empty; pass an n x n system matrix with n >= 1.")
    A1m = as_matrix("A1", A1)
    if A1m.shape != (n, n):
        raise ShapeError(
            f"A1 must have the same shape as A0 ({n}x{n}) but has shape {A1m.shape[0]}x{A1m.shape[1]}; "
            "pass the delayed-state matrix of the same system."
        )
    return A0, A1m


def _sorted_desc(z: ArrayLike) -> ComplexArray:
    """Roots sorted by real part, descending (ties: larger imaginary part first)."""
    z = np.asarray(z, dtype=complex).ravel()
    if z.size == 0:
        return z
    key_re = np.round(z.real, 10)
    order = np.lexsort((-z.imag, -key_re))
    return z[order]


# =============================================================================
# structure: independent diagonal blocks
# =============================================================================
@dataclass
class _Block:
    idx: NDArray[np.int64]
    A0: FloatArray
    A1: FloatArray
    copies: int = 1


def _blocks(A0: FloatArray, A1: FloatArray, strong: bool = False) -> list[_Block]:
    """Split ``(A0, A1)`` into decoupled diagonal blocks (connected components of the
    sparsity pattern); identical blocks are kept once with a copy count.

    The roots of a block-diagonal system are the union of the blocks' roots,
    so each block is analysed alone (e.g. the three axes of ``J^c``).  With
    ``strong=True`` the blocks are the strongly connected components of the
    directed pattern: a permutation makes ``A0`` and ``A1`` block triangular
    with these diagonal blocks, so ``det Delta`` is still the product of the
    blocks' (roots, crossings and ``rho((j w I - A0)^-1 A1)`` are the blocks'),
    though the off-diagonal coupling is not zero (see :mod:`uavgames.delay._structure`).
    """
    pat = (A0 != 0) | (A1 != 0)
    if strong:
        ncomp, labels = connected_components(csr_matrix(pat), directed=True, connection="strong")
    else:
        ncomp, labels = connected_components(csr_matrix(pat | pat.T), directed=False)
    out: dict[tuple, _Block] = {}
    for c in range(ncomp):
        idx = np.flatnonzero(labels == c)
        b0 = A0[np.ix_(idx, idx)]
        b1 = A1[np.ix_(idx, idx)]
        key = (b0.shape, b0.tobytes(), b1.tobytes())
        if key in out:
            out[key].copies += 1
        else:
            out[key] = _Block(idx, b0, b1)
    return list(out.values())


def lowest_in_component(n: int, i: np.ndarray, j: np.ndarray) -> list[int]:
    """For each of ``n`` nodes linked by the undirected edges ``(i[e], j[e])``, the lowest node index of its
    connected component (single-linkage clusters, by :func:`scipy.sparse.csgraph.connected_components`)."""
    graph = csr_matrix((np.ones(len(i)), (np.asarray(i, int), np.asarray(j, int))), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    low: dict[int, int] = {}
    for k, lab in enumerate(labels.tolist()):
        low.setdefault(lab, k)
    return [low[lab] for lab in labels.tolist()]
