"""Boundary checks shared by the linear-algebra layer.

Every public solver in :mod:`uavgames.linalg` converts its inputs with
:func:`as_matrix` (float, 2-D, finite, right shape) and then uses the
predicates and ``require_*`` helpers below.  The helpers raise the named
errors of :mod:`uavgames.errors`; their messages say which argument was wrong
and what to change.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavgames.errors import NotFiniteError, NotPositiveDefiniteError, ShapeError

__all__ = [
    "as_matrix",
    "as_square",
    "as_vector",
    "as_positive_scalar",
    "is_symmetric",
    "symmetrize",
    "is_hurwitz",
    "require_symmetric",
    "is_psd",
    "require_psd",
    "require_pd",
    "spectral_abscissa",
]

FloatArray = NDArray[np.float64]

#: Default relative tolerance of the symmetry and definiteness checks.
SYM_RTOL: float = 1e-10


def _to_float_array(name: str, X: ArrayLike) -> FloatArray:
    try:
        arr = np.asarray(X)
    except Exception as exc:  # pragma: no cover - exotic inputs
        raise ShapeError(f"{name} could not be converted to an array ({exc}); pass a numeric array.") from exc
    if np.iscomplexobj(arr):
        if np.any(np.imag(arr) != 0):
            raise ShapeError(f"{name} has complex entries; pass a real-valued array.")
        arr = np.real(arr)
    if arr.dtype == object or not (np.issubdtype(arr.dtype, np.number) or arr.dtype == bool):
        raise ShapeError(f"{name} must be a numeric array, got dtype {arr.dtype}; pass floats.")
    return np.array(arr, dtype=np.float64)  # always a copy: callers may not alias inputs


def _check_finite(name: str, arr: FloatArray) -> None:
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))
        where = ", ".join(str(tuple(int(i) for i in idx)) for idx in bad[:5])
        more = "" if len(bad) <= 5 else f" (and {len(bad) - 5} more)"
        raise NotFiniteError(
            f"{name} contains NaN or infinity at index {where}{more}; "
            "replace these entries with finite numbers."
        )


def as_matrix(
    name: str,
    X: ArrayLike,
    shape: Sequence[int | None] | None = None,
) -> FloatArray:
    """Convert ``X`` to a finite float 2-D array, checking its shape.

    Parameters
    ----------
    name : str
        Name of the argument, used in error messages (e.g. ``"B"``).
    X : array_like
        The matrix.  A scalar is accepted as a 1x1 matrix; a 1-D array is
        rejected because it is ambiguous (row or column?).
    shape : sequence of (int or None), optional
        Expected ``(rows, cols)``; ``None`` in either place accepts any size.

    Returns
    -------
    ndarray, shape (rows, cols)
        A fresh float64 copy of ``X``.

    Raises
    ------
    ShapeError
        ``X`` is not 2-D (or a scalar), is complex, or has the wrong shape.
    NotFiniteError
        ``X`` contains NaN or infinity.
    """
    arr = _to_float_array(name, X)
    if arr.ndim == 0:
        arr = arr.reshape(1, 1)
    if arr.ndim != 2:
        hint = ""
        if arr.ndim == 1:
            hint = f" (for a column vector use np.reshape({name}, (-1, 1)), for a row np.reshape({name}, (1, -1)))"
        raise ShapeError(f"{name} must be a 2-D matrix, got an array with shape {arr.shape}{hint}.")
    if shape is not None:
        if len(shape) != 2:
            raise ValueError("shape must have two entries (rows, cols)")  # programming error
        for axis, (want, got) in enumerate(zip(shape, arr.shape)):
            if want is not None and want != got:
                what = "rows" if axis == 0 else "columns"
                exp = "x".join("?" if s is None else str(s) for s in shape)
                raise ShapeError(
                    f"{name} must have shape {exp} but has shape {arr.shape[0]}x{arr.shape[1]} "
                    f"({got} {what} instead of {want}); pass a matrix with {want} {what}."
                )
    _check_finite(name, arr)
    return arr


def as_square(name: str, X: ArrayLike, n: int | None = None) -> FloatArray:
    """Like :func:`as_matrix` but require a square ``n x n`` matrix.

    Parameters
    ----------
    name : str
        Argument name for messages.
    X : array_like, shape (n, n)
        The matrix.
    n : int, optional
        Required size; any square size when omitted.

    Returns
    -------
    ndarray, shape (n, n)

    Raises
    ------
    ShapeError, NotFiniteError
    """
    arr = as_matrix(name, X)
    if arr.shape[0] != arr.shape[1]:
        raise ShapeError(f"{name} must be square but has shape {arr.shape[0]}x{arr.shape[1]}; pass an n x n matrix.")
    if n is not None and arr.shape[0] != n:
        raise ShapeError(f"{name} must be {n}x{n} to match the state dimension but is {arr.shape[0]}x{arr.shape[1]}.")
    return arr


def as_vector(name: str, x: ArrayLike, n: int | None = None) -> FloatArray:
    """Convert ``x`` to a finite float 1-D array of length ``n`` (any if None).

    Raises
    ------
    ShapeError, NotFiniteError
    """
    arr = _to_float_array(name, x)
    if arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.ndim != 1:
        raise ShapeError(f"{name} must be a 1-D vector, got an array with shape {arr.shape}.")
    if n is not None and arr.shape[0] != n:
        raise ShapeError(f"{name} must have length {n} but has length {arr.shape[0]}.")
    _check_finite(name, arr)
    return arr


def as_positive_scalar(name: str, value: float) -> float:
    """Return ``value`` as a float, requiring it to be finite and > 0.

    Raises
    ------
    NotFiniteError
        ``value`` is NaN or infinite.
    NotPositiveDefiniteError
        ``value <= 0``.
    ShapeError
        ``value`` is not a scalar.
    """
    arr = _to_float_array(name, value)
    if arr.size != 1:
        raise ShapeError(f"{name} must be a scalar, got an array with shape {arr.shape}.")
    v = float(arr.reshape(()))
    if not np.isfinite(v):
        raise NotFiniteError(f"{name} must be a finite number, got {v}; pass a finite positive value.")
    if v <= 0:
        raise NotPositiveDefiniteError(f"{name} must be > 0, got {v}; pass a positive value.")
    return v


def is_symmetric(X: FloatArray, rtol: float = SYM_RTOL) -> bool:
    """True if ``||X - X'||_F <= rtol * max(||X||_F, tiny)``."""
    scale = max(float(np.linalg.norm(X)), np.finfo(float).tiny)
    return bool(np.linalg.norm(X - X.T) <= rtol * scale)


def symmetrize(X: FloatArray) -> FloatArray:
    """Return ``(X + X') / 2``."""
    return 0.5 * (X + X.T)


def require_symmetric(name: str, X: FloatArray, rtol: float = SYM_RTOL) -> FloatArray:
    """Raise :class:`NotPositiveDefiniteError` unless ``X`` is symmetric; return it symmetrised."""
    if not is_symmetric(X, rtol):
        asym = float(np.linalg.norm(X - X.T) / max(np.linalg.norm(X), np.finfo(float).tiny))
        raise NotPositiveDefiniteError(
            f"{name} must be symmetric but ||{name} - {name}'||/||{name}|| = {asym:.3g}; "
            f"pass (M + M')/2 or a symmetric matrix."
        )
    return symmetrize(X)


def is_psd(X: ArrayLike, rtol: float = SYM_RTOL) -> bool:
    """Whether the symmetric part of ``X`` is positive semidefinite to ``rtol``.

    The rule of every PSD check of the package: ``min eig >= -rtol * max(||X_s||_2, 1)`` with
    ``X_s = (X + X')/2``.  The empty matrix is PSD; a matrix with a NaN is not.
    """
    Xs = symmetrize(np.asarray(X, dtype=float))
    if Xs.size == 0:
        return True
    if not np.isfinite(Xs).all():
        return False
    w = np.linalg.eigvalsh(Xs)
    return bool(w[0] >= -rtol * max(float(np.max(np.abs(w))), 1.0))


def require_psd(name: str, X: FloatArray, rtol: float = SYM_RTOL) -> FloatArray:
    """Require ``X`` symmetric positive semidefinite; return it symmetrised.

    The smallest eigenvalue must satisfy ``min eig >= -rtol * max(||X||_2, 1)`` (:func:`is_psd`).

    Raises
    ------
    NotPositiveDefiniteError
    """
    Xs = require_symmetric(name, X, rtol)
    if not is_psd(Xs, rtol):
        w = np.linalg.eigvalsh(Xs)
        raise NotPositiveDefiniteError(
            f"{name} must be positive semidefinite but its smallest eigenvalue is {w[0]:.6g}; "
            f"pass a PSD matrix such as C'C."
        )
    return Xs


def require_pd(name: str, X: FloatArray, rtol: float = SYM_RTOL) -> FloatArray:
    """Require ``X`` symmetric positive definite; return it symmetrised.

    The smallest eigenvalue must satisfy ``min eig > rtol * ||X||_2`` (so that
    ``X`` can be inverted to working accuracy).

    Raises
    ------
    NotPositiveDefiniteError
    """
    Xs = require_symmetric(name, X, rtol)
    w = np.linalg.eigvalsh(Xs)
    scale = float(np.max(np.abs(w))) if w.size else 0.0
    if w.size == 0 or w[0] <= rtol * scale or w[0] <= 0:
        smallest = w[0] if w.size else float("nan")
        raise NotPositiveDefiniteError(
            f"{name} must be positive definite but its smallest eigenvalue is {smallest:.6g}; "
            f"pass a symmetric matrix with strictly positive eigenvalues (e.g. a positive diagonal)."
        )
    return Xs


def spectral_abscissa(A: ArrayLike) -> float:
    """Largest real part of the eigenvalues of the square matrix ``A``."""
    M = as_square("A", A)
    if M.size == 0:
        return -np.inf
    return float(np.max(np.linalg.eigvals(M).real))


def is_hurwitz(A: ArrayLike, margin: float = 0.0) -> bool:
    """True if every eigenvalue of ``A`` has real part ``< -margin``.

    Parameters
    ----------
    A : array_like, shape (n, n)
        Square matrix.
    margin : float, default 0.0
        Required stability margin (``>= 0``).

    Returns
    -------
    bool
    """
    return spectral_abscissa(A) < -float(margin)
