"""Continuous-time Lyapunov equation with verified solutions.

Convention (used everywhere in uavgames)::

    A' X + X A + Q = 0

i.e. the *observability-type* equation whose solution for Hurwitz ``A`` and
``Q >= 0`` is ``X = int_0^inf exp(A't) Q exp(At) dt >= 0``.  This is the
transpose convention of :func:`scipy.linalg.solve_continuous_lyapunov`, which
solves ``a x + x a^H = q``; we call it with ``a = A'`` and ``q = -Q``.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray

from uavgames.errors import LyapunovError
from uavgames.linalg.checks import as_square, is_symmetric, symmetrize

__all__ = ["solve_lyapunov", "lyapunov_residual"]

FloatArray = NDArray[np.float64]


def lyapunov_residual(A: FloatArray, X: FloatArray, Q: FloatArray) -> float:
    """Relative residual of ``A'X + XA + Q = 0``.

    Returns ``||A'X + XA + Q||_F / (2 ||A||_F ||X||_F + ||Q||_F)`` (the
    absolute residual when the denominator is zero).
    """
    R = A.T @ X + X @ A + Q
    denom = 2.0 * np.linalg.norm(A) * np.linalg.norm(X) + np.linalg.norm(Q)
    num = float(np.linalg.norm(R))
    return num / denom if denom > 0 else num


def solve_lyapunov(
    A: ArrayLike,
    Q: ArrayLike,
    *,
    rtol: float = 1e-9,
    sep_tol: float = 1e-10,
) -> FloatArray:
    """Solve ``A'X + XA + Q = 0`` for ``X`` and verify the solution.

    Parameters
    ----------
    A : array_like, shape (n, n)
        System matrix.  Need not be Hurwitz, but no two eigenvalues may sum
        to zero (``lambda_i + lambda_j != 0``), otherwise the equation is
        singular.
    Q : array_like, shape (n, n)
        Right-hand side.  When ``Q`` is symmetric (to ~1e-10 relative) it is
        symmetrised and so is the returned ``X``; a non-symmetric ``Q`` is
        solved as given.
    rtol : float, default 1e-9
        Bound on the relative residual (see :func:`lyapunov_residual`).
    sep_tol : float, default 1e-10
        The equation is declared singular when
        ``min_{i,j} |lambda_i + lambda_j| <= sep_tol * max(1, max_i |lambda_i|)``.

    Returns
    -------
    X : ndarray, shape (n, n)
        The unique solution (symmetric when ``Q`` is).  For Hurwitz ``A`` and
        ``Q >= 0`` it is PSD (the cost matrix evaluated by each step of
        :func:`uavgames.linalg.kleinman`).

    Raises
    ------
    ShapeError, NotFiniteError
        Malformed inputs.
    LyapunovError
        The equation is (nearly) singular, the solver failed, or the
        solution's residual exceeds ``rtol``.
    """
    A = as_square("A", A)
    n = A.shape[0]
    Q = as_square("Q", Q, n)
    if n == 0:
        return np.zeros((0, 0))
    sym = is_symmetric(Q)
    if sym:
        Q = symmetrize(Q)

    lam = np.linalg.eigvals(A)
    sums = lam[:, None] + lam[None, :]
    idx = np.unravel_index(np.argmin(np.abs(sums)), sums.shape)
    scale = max(1.0, float(np.max(np.abs(lam))))
    if np.abs(sums[idx]) <= sep_tol * scale:
        i, j = (int(k) for k in idx)
        raise LyapunovError(
            "the Lyapunov equation A'X + XA + Q = 0 is singular: eigenvalues "
            f"lambda_{i + 1} = {lam[i]:.6g} and lambda_{j + 1} = {lam[j]:.6g} of A sum to "
            f"{sums[idx]:.3g} (~0), so the solution is not unique or does not exist; "
            "make A Hurwitz (or shift it) so that no two eigenvalues sum to zero."
        )

    try:
        X = sla.solve_continuous_lyapunov(A.T, -Q)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise LyapunovError(
            f"scipy failed to solve A'X + XA + Q = 0 ({exc}); check that A is well conditioned "
            "and no two eigenvalues of A sum to (nearly) zero."
        ) from exc
    X = np.asarray(np.real_if_close(X), dtype=np.float64)
    if not np.all(np.isfinite(X)):
        raise LyapunovError(
            "the Lyapunov solution contains NaN or infinity; the equation is numerically singular "
            "(eigenvalues of A nearly sum to zero) -- make A more stable or rescale it."
        )
    if sym:
        X = symmetrize(X)
    res = lyapunov_residual(A, X, Q)
    if not res <= rtol:
        raise LyapunovError(
            f"the Lyapunov solution has relative residual {res:.3g} > rtol = {rtol:.3g}; "
            "A is probably ill conditioned (eigenvalues close to summing to zero) -- rescale A "
            "or loosen rtol if this accuracy is acceptable."
        )
    return X
