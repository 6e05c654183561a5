r"""Vectorisation operators and the quadratic basis used by least-squares Riccati learning.

Conventions (Magnus & Neudecker):

* ``vec(X)`` stacks the *columns* of ``X`` (Fortran order):
  ``vec([[a, b], [c, d]]) = [a, c, b, d]``.
* ``vech(X)`` stacks the columns of the *lower* triangle (diagonal
  included): ``vech([[a, b], [c, d]]) = [a, c, d]``; length ``n(n+1)/2``.
* ``D_n vech(X) = vec(X)`` for symmetric ``X`` (duplication matrix),
  ``L_n vec(X) = vech(X)`` for any ``X`` (elimination matrix),
  ``K_{m,n} vec(A) = vec(A')`` for ``A`` of shape (m, n) (commutation matrix).
* ``svec(P)`` stacks the *upper* triangle of the symmetric ``P`` row by row
  (the order of :func:`numpy.triu_indices`), **off-diagonal entries doubled**:
  ``svec(P) = [P11, 2 P12, ..., 2 P1n, P22, 2 P23, ..., Pnn]``.  This is
  *not* the isometric ``sqrt(2)`` svec of semidefinite programming.  Because
  ``(i, j), i <= j`` row by row visits the same unordered pairs in the same
  order as ``vech`` visits ``(j, i)``, ``svec(P) = vech(P)`` with the
  off-diagonal entries doubled.
* ``quad_basis(x) = [x1^2, x1 x2, ..., x1 xn, x2^2, x2 x3, ..., xn^2]``
  (products ``x_i x_j`` for ``i <= j`` in the same order), so that

  .. math:: x' P x = \mathrm{quad\_basis}(x) \cdot \mathrm{svec}(P).

All vectorisations accept batches: ``vec``/``vech``/``svec`` act on the last
two axes of ``(..., m, n)`` arrays and ``quad_basis`` on the last axis of
``(..., n)`` arrays.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavgames.errors import NotFiniteError, ShapeError

__all__ = [
    "vec",
    "unvec",
    "vech",
    "unvech",
    "svec",
    "unsvec",
    "quad_basis",
    "duplication_matrix",
    "elimination_matrix",
    "commutation_matrix",
    "tri_size",
]

FloatArray = NDArray[np.float64]


def _arr(name: str, X: ArrayLike, min_ndim: int) -> FloatArray:
    arr = np.asarray(X, dtype=np.float64)
    if arr.ndim < min_ndim:
        raise ShapeError(f"{name} must have at least {min_ndim} dimension(s), got shape {arr.shape}.")
    if not np.all(np.isfinite(arr)):
        raise NotFiniteError(f"{name} contains NaN or infinity; pass finite values.")
    return arr


def _square(name: str, X: ArrayLike) -> FloatArray:
    arr = _arr(name, X, 2)
    if arr.shape[-1] != arr.shape[-2]:
        raise ShapeError(f"{name} must be square in its last two axes, got shape {arr.shape}.")
    return arr


def tri_size(n: int) -> int:
    """``n (n + 1) / 2``: length of ``vech``/``svec`` of an ``n x n`` matrix."""
    return n * (n + 1) // 2


def _tri_order(k: int, name: str) -> int:
    n = int(round((np.sqrt(8 * k + 1) - 1) / 2))
    if tri_size(n) != k:
        raise ShapeError(f"{name} has length {k}, which is not n(n+1)/2 for any integer n.")
    return n


def _check_n(n: int, name: str = "n") -> int:
    if int(n) != n or n < 0:
        raise ShapeError(f"{name} must be a nonnegative integer, got {n!r}.")
    return int(n)


def vec(X: ArrayLike) -> FloatArray:
    """Column-stacking vectorisation.

    Parameters
    ----------
    X : array_like, shape (..., m, n)

    Returns
    -------
    ndarray, shape (..., m * n)
        ``vec(X)[..., i + m j] = X[..., i, j]``.
    """
    arr = _arr("X", X, 2)
    m, n = arr.shape[-2:]
    return np.swapaxes(arr, -1, -2).reshape(arr.shape[:-2] + (m * n,))


def unvec(v: ArrayLike, shape: Sequence[int]) -> FloatArray:
    """Inverse of :func:`vec`.

    Parameters
    ----------
    v : array_like, shape (..., m * n)
    shape : (int, int)
        ``(m, n)``.

    Returns
    -------
    ndarray, shape (..., m, n)
    """
    arr = _arr("v", v, 1)
    if len(shape) != 2:
        raise ShapeError(f"shape must be (m, n), got {shape!r}.")
    m, n = (_check_n(s, "shape entry") for s in shape)
    if arr.shape[-1] != m * n:
        raise ShapeError(f"v has length {arr.shape[-1]} but shape {m}x{n} needs {m * n} entries.")
    return np.swapaxes(arr.reshape(arr.shape[:-1] + (n, m)), -1, -2).copy()


def vech(X: ArrayLike) -> FloatArray:
    """Half-vectorisation: columns of the lower triangle (diagonal included).

    Parameters
    ----------
    X : array_like, shape (..., n, n)

    Returns
    -------
    ndarray, shape (..., n (n + 1) / 2)
        ``[X11, X21, ..., Xn1, X22, X32, ..., Xnn]``.
    """
    arr = _square("X", X)
    n = arr.shape[-1]
    cols, rows = np.triu_indices(n)  # (j, i) with j <= i, ordered by j then i
    return arr[..., rows, cols]


def unvech(v: ArrayLike) -> FloatArray:
    """Inverse of :func:`vech` for symmetric matrices.

    Parameters
    ----------
    v : array_like, shape (..., n (n + 1) / 2)

    Returns
    -------
    ndarray, shape (..., n, n)
        Symmetric matrix ``X`` with ``vech(X) = v``.
    """
    arr = _arr("v", v, 1)
    n = _tri_order(arr.shape[-1], "v")
    cols, rows = np.triu_indices(n)
    out = np.zeros(arr.shape[:-1] + (n, n))
    out[..., rows, cols] = arr
    out[..., cols, rows] = arr
    return out


def svec(P: ArrayLike) -> FloatArray:
    """Upper triangle row by row with off-diagonals doubled (see module doc).

    Parameters
    ----------
    P : array_like, shape (..., n, n)
        Symmetric matrix.  Only the upper triangle is read.

    Returns
    -------
    ndarray, shape (..., n (n + 1) / 2)
        ``[P11, 2 P12, ..., 2 P1n, P22, ..., Pnn]`` so that
        ``x' P x = quad_basis(x) @ svec(P)``.
    """
    arr = _square("P", P)
    n = arr.shape[-1]
    r, c = np.triu_indices(n)
    w = np.where(r == c, 1.0, 2.0)
    return arr[..., r, c] * w


def unsvec(p: ArrayLike) -> FloatArray:
    """Inverse of :func:`svec`: the symmetric ``P`` with ``svec(P) = p``.

    Parameters
    ----------
    p : array_like, shape (..., n (n + 1) / 2)

    Returns
    -------
    ndarray, shape (..., n, n)
    """
    arr = _arr("p", p, 1)
    n = _tri_order(arr.shape[-1], "p")
    r, c = np.triu_indices(n)
    vals = arr * np.where(r == c, 1.0, 0.5)
    out = np.zeros(arr.shape[:-1] + (n, n))
    out[..., r, c] = vals
    out[..., c, r] = vals
    return out


def quad_basis(x: ArrayLike) -> FloatArray:
    """Quadratic basis ``xbar`` with ``x' P x = xbar . svec(P)``.

    Parameters
    ----------
    x : array_like, shape (..., n)
        State vector(s).

    Returns
    -------
    ndarray, shape (..., n (n + 1) / 2)
        ``[x1^2, x1 x2, ..., x1 xn, x2^2, ..., xn^2]`` (``x_i x_j`` for
        ``i <= j``, row-major over the upper triangle).
    """
    arr = _arr("x", x, 1)
    n = arr.shape[-1]
    r, c = np.triu_indices(n)
    return arr[..., r] * arr[..., c]


def duplication_matrix(n: int) -> FloatArray:
    """Duplication matrix ``D_n``, shape (n^2, n(n+1)/2): ``D_n vech(X) = vec(X)`` for symmetric ``X``."""
    n = _check_n(n)
    Dn = np.zeros((n * n, tri_size(n)))
    cols, rows = np.triu_indices(n)  # k-th vech entry is X[rows[k], cols[k]]
    k = np.arange(tri_size(n))
    Dn[rows + n * cols, k] = 1.0
    Dn[cols + n * rows, k] = 1.0
    return Dn


def elimination_matrix(n: int) -> FloatArray:
    """Elimination matrix ``L_n``, shape (n(n+1)/2, n^2): ``L_n vec(X) = vech(X)`` for any ``X``."""
    n = _check_n(n)
    Ln = np.zeros((tri_size(n), n * n))
    cols, rows = np.triu_indices(n)
    Ln[np.arange(tri_size(n)), rows + n * cols] = 1.0
    return Ln


def commutation_matrix(m: int, n: int) -> FloatArray:
    """Commutation matrix ``K_{m,n}``, shape (mn, mn): ``K_{m,n} vec(A) = vec(A')`` for ``A`` (m x n)."""
    m = _check_n(m, "m")
    n = _check_n(n, "n")
    K = np.zeros((m * n, m * n))
    i, j = np.meshgrid(np.arange(m), np.arange(n), indexing="ij")
    # vec(A)[i + m j] = A[i, j]; vec(A')[j + n i] = A'[j, i] = A[i, j]
    K[(j + n * i).ravel(), (i + m * j).ravel()] = 1.0
    return K
