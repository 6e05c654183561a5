"""Rank tests of linear systems: observability, controllability (PBH), right inverses.

All rank decisions use singular values with the tolerance
``rank_tol * max(1, sigma_max)``; ``rank_tol`` defaults to ``1e-10`` for
Kalman matrices and ``1e-8`` for the PBH tests (computed eigenvalues of
defective matrices are only accurate to ``~sqrt(eps)``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavgames.errors import RankDeficientError, ShapeError
from uavgames.linalg.checks import as_matrix, as_square

__all__ = [
    "observability_matrix",
    "controllability_matrix",
    "is_observable",
    "is_controllable",
    "Mode",
    "uncontrollable_modes",
    "unobservable_modes",
    "is_stabilizable",
    "is_detectable",
    "right_inverse",
]

FloatArray = NDArray[np.float64]

_KALMAN_RANK_TOL = 1e-10
_PBH_RANK_TOL = 1e-8


def _rank(M: FloatArray, rank_tol: float) -> int:
    if M.size == 0:
        return 0
    s = np.linalg.svd(M, compute_uv=False)
    return int(np.sum(s > rank_tol * max(1.0, float(s[0]))))


def observability_matrix(A: ArrayLike, C: ArrayLike) -> FloatArray:
    """Kalman observability matrix ``O = [C; C A; ...; C A^(n-1)]``.

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix.
    C : array_like, shape (p, n)
        Output matrix.

    Returns
    -------
    ndarray, shape (n * p, n)
        Block rows ``C A^k`` for ``k = 0..n-1`` (same layout as ``control.obsv``).

    Raises
    ------
    ShapeError, NotFiniteError
    """
    A = as_square("A", A)
    n = A.shape[0]
    C = as_matrix("C", C, (None, n))
    blocks = []
    CAk = C
    for _ in range(n):
        blocks.append(CAk)
        CAk = CAk @ A
    if not blocks:
        return np.zeros((0, 0))
    return np.vstack(blocks)


def controllability_matrix(A: ArrayLike, B: ArrayLike) -> FloatArray:
    """Kalman controllability matrix ``[B, A B, ..., A^(n-1) B]``, shape (n, n * m).

    Raises
    ------
    ShapeError, NotFiniteError
    """
    A = as_square("A", A)
    n = A.shape[0]
    B = as_matrix("B", B, (n, None))
    return observability_matrix(A.T, B.T).T


def is_observable(A: ArrayLike, C: ArrayLike, rank_tol: float = _KALMAN_RANK_TOL) -> bool:
    """True if ``rank observability_matrix(A, C) == n`` (numerical rank, see module doc)."""
    O = observability_matrix(A, C)
    n = O.shape[1]
    return _rank(O, rank_tol) == n


def is_controllable(A: ArrayLike, B: ArrayLike, rank_tol: float = _KALMAN_RANK_TOL) -> bool:
    """True if ``rank controllability_matrix(A, B) == n``."""
    Wc = controllability_matrix(A, B)
    return _rank(Wc, rank_tol) == Wc.shape[0]


@dataclass(frozen=True)
class Mode:
    """An eigenvalue of ``A`` that fails a PBH rank test.

    Attributes
    ----------
    eigenvalue : complex
        The eigenvalue ``lambda`` of ``A``.
    vector : ndarray, shape (n,)
        Unit (complex) vector ``w`` with ``w^H [A - lambda I, B] ~ 0``
        (uncontrollable mode: left eigenvector orthogonal to ``B``) or
        ``[A - lambda I; C] w ~ 0`` (unobservable mode: right eigenvector in
        the kernel of ``C``).
    sigma : float
        Smallest singular value of the PBH matrix (relative to its largest).
    """

    eigenvalue: complex
    vector: NDArray[np.complex128]
    sigma: float

    def describe(self, label: str = "vector") -> str:
        """Human-readable ``lambda = ... (<label> [...])`` with the vector rounded."""
        lam = self.eigenvalue
        lam_s = f"{lam.real:.6g}" if abs(lam.imag) < 1e-12 else f"{lam.real:.6g}{lam.imag:+.6g}j"
        v = self.vector
        if np.allclose(v.imag, 0, atol=1e-12):
            v_s = np.array2string(v.real, precision=4, suppress_small=True)
        else:
            v_s = np.array2string(v, precision=4, suppress_small=True)
        return f"lambda = {lam_s} ({label} {v_s})"


def _pbh_modes(
    A: FloatArray,
    X: FloatArray,
    *,
    rows: bool,
    only_unstable: bool,
    stab_tol: float,
    rank_tol: float,
) -> list[Mode]:
    """Eigenvalues of A where [A - lam I, X] (rows=True) or [A - lam I; X] loses rank."""
    n = A.shape[0]
    if n == 0:
        return []
    lam = np.linalg.eigvals(A)
    scale = max(1.0, float(np.max(np.abs(lam))))
    modes: list[Mode] = []
    seen: list[complex] = []
    for lm in lam:
        if only_unstable and lm.real < -stab_tol * scale:
            continue
        if any(abs(lm - s) <= 1e-9 * scale for s in seen):
            continue
        seen.append(complex(lm))
        shifted = A.astype(complex) - lm * np.eye(n)
        M = np.hstack([shifted, X.astype(complex)]) if rows else np.vstack([shifted, X.astype(complex)])
        U, s, Vh = np.linalg.svd(M)
        smax = max(1.0, float(s[0]))
        smin = float(s[n - 1]) if len(s) >= n else 0.0
        if smin <= rank_tol * smax:
            vec = U[:, n - 1] if rows else Vh[n - 1, :].conj()
            # normalise the phase so that the largest entry is real positive
            k = int(np.argmax(np.abs(vec)))
            vec = vec * (abs(vec[k]) / vec[k])
            modes.append(Mode(complex(lm), vec, smin / smax))
    return modes


def uncontrollable_modes(
    A: ArrayLike,
    B: ArrayLike,
    *,
    only_unstable: bool = True,
    stab_tol: float = 1e-10,
    rank_tol: float = _PBH_RANK_TOL,
) -> list[Mode]:
    """PBH test: eigenvalues ``lambda`` of ``A`` with ``rank [A - lambda I, B] < n``.

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n, m)
    only_unstable : bool, default True
        Test only eigenvalues with ``Re lambda >= -stab_tol * max(1, |lambda|_max)``
        (unstable and imaginary-axis modes), which is the stabilizability test.
    stab_tol, rank_tol : float
        Relative tolerances of the stability and rank decisions.

    Returns
    -------
    list of Mode
        Empty when the (unstable part of the) pair is controllable.
    """
    A = as_square("A", A)
    B = as_matrix("B", B, (A.shape[0], None))
    return _pbh_modes(A, B, rows=True, only_unstable=only_unstable, stab_tol=stab_tol, rank_tol=rank_tol)


def unobservable_modes(
    A: ArrayLike,
    C: ArrayLike,
    *,
    only_unstable: bool = True,
    stab_tol: float = 1e-10,
    rank_tol: float = _PBH_RANK_TOL,
) -> list[Mode]:
    """PBH test: eigenvalues ``lambda`` of ``A`` with ``rank [A - lambda I; C] < n``.

    See :func:`uncontrollable_modes` for the parameters.
    """
    A = as_square("A", A)
    C = as_matrix("C", C, (None, A.shape[0]))
    return _pbh_modes(A, C, rows=False, only_unstable=only_unstable, stab_tol=stab_tol, rank_tol=rank_tol)


def is_stabilizable(A: ArrayLike, B: ArrayLike, **kw: float) -> bool:
    """True if every unstable or imaginary-axis mode of ``A`` is controllable from ``B`` (PBH)."""
    return not uncontrollable_modes(A, B, **kw)  # type: ignore[arg-type]


def is_detectable(A: ArrayLike, C: ArrayLike, **kw: float) -> bool:
    """True if every unstable or imaginary-axis mode of ``A`` is observable from ``C`` (PBH)."""
    return not unobservable_modes(A, C, **kw)  # type: ignore[arg-type]


def right_inverse(C: ArrayLike, rank_tol: float = 1e-10) -> FloatArray:
    """Moore-Penrose right inverse ``C^+ = C' (C C')^{-1}`` of a full-row-rank ``C``.

    Parameters
    ----------
    C : array_like, shape (p, n)
        Matrix with ``p <= n`` and ``rank C = p``.
    rank_tol : float, default 1e-10
        ``C`` is rank deficient when ``sigma_min(C) <= rank_tol * sigma_max(C)``.

    Returns
    -------
    ndarray, shape (n, p)
        ``C^+`` with ``C @ C^+ = I_p``.

    Raises
    ------
    ShapeError, NotFiniteError
        ``C`` is not a finite 2-D array.
    RankDeficientError
        ``C`` does not have full row rank (including ``p > n``).
    """
    C = as_matrix("C", C)
    p, n = C.shape
    if p == 0:
        raise ShapeError("C has no rows; pass a p x n matrix with p >= 1.")
    if p > n:
        raise RankDeficientError(
            f"C must have full row rank for a right inverse, but it is {p}x{n} with more rows than "
            f"columns (rank <= {n} < {p}); remove redundant outputs (rows) of C."
        )
    s = np.linalg.svd(C, compute_uv=False)
    if s[-1] <= rank_tol * max(float(s[0]), np.finfo(float).tiny):
        rank = int(np.sum(s > rank_tol * s[0]))
        raise RankDeficientError(
            f"C must have full row rank {p} for a right inverse, but its rank is {rank} "
            f"(smallest singular value {s[-1]:.3g}, largest {s[0]:.3g}); remove or combine "
            "linearly dependent rows of C."
        )
    # C' (C C')^{-1} computed as the transpose of a solve (C C' is SPD).
    return np.linalg.solve(C @ C.T, C).T
