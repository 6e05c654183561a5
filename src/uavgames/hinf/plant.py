"""The H-infinity static output-feedback problem data (seed eqs. 4.1-4.5).

Dimensions follow the seed's chapter 4: ``x`` has ``n`` states, ``u`` has
``m`` inputs, the disturbance ``d`` has ``p`` channels and the output ``y``
has ``q`` rows::

    xdot = A x + B u + D d,   y = C x,
    J = int x'Qx + u'Ru - gamma^2 d'd dt.

(:mod:`uavgames.linalg` calls the disturbance dimension ``q``; only the names
differ.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavgames.core.arrays import readonly
from uavgames.errors import RankDeficientError, ShapeError
from uavgames.linalg import (
    as_matrix,
    as_positive_scalar,
    as_square,
    require_pd,
    require_psd,
    require_stabilizable,
    right_inverse,
)
from uavgames.models import f16_lateral as f16

__all__ = ["HinfPlant", "make_plant", "f16_lateral"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class HinfPlant:
    """Validated plant, weights and attenuation level of (4.1)-(4.5).

    Build it with :func:`make_plant` (which validates) or :func:`f16_lateral`.
    All arrays are read-only.

    Attributes
    ----------
    A, B, C, D : ndarray
        ``(n, n)``, ``(n, m)``, ``(q, n)`` (full row rank), ``(n, p)``.
    Q, R : ndarray
        ``(n, n)`` symmetric PSD and ``(m, m)`` symmetric PD weights (4.2).
    gamma : float
        Prescribed attenuation level (4.3).
    F0 : ndarray (m, n) or None
        Initial stabilising state-feedback gain (Algorithms 1-3).
    L : ndarray (m, n) or None
        Additive gain of Theorem 5 (4.9)-(4.10); None means L = 0.
    X0 : ndarray (n, n)
        ``x(0) x(0)'`` (or its expectation) of the cost ``tr(P X0)`` (4.21); identity by default.
    Cplus : ndarray (n, q)
        Right inverse ``C' (C C')^-1``.
    name : str
    """

    A: FloatArray
    B: FloatArray
    C: FloatArray
    D: FloatArray
    Q: FloatArray
    R: FloatArray
    gamma: float
    F0: FloatArray | None
    L: FloatArray | None
    X0: FloatArray
    Cplus: FloatArray
    name: str = "plant"

    @property
    def n(self) -> int:
        return self.A.shape[0]

    @property
    def m(self) -> int:
        return self.B.shape[1]

    @property
    def p(self) -> int:
        """Number of disturbance channels (columns of D)."""
        return self.D.shape[1]

    @property
    def q(self) -> int:
        """Number of outputs (rows of C)."""
        return self.C.shape[0]

    def with_(self, **changes) -> "HinfPlant":
        """A validated copy with some fields replaced (e.g. ``gamma=3.0``)."""
        fields = dict(A=self.A, B=self.B, C=self.C, D=self.D, Q=self.Q, R=self.R, gamma=self.gamma,
                      F0=self.F0, L=self.L, X0=self.X0, name=self.name)
        fields.update(changes)
        return make_plant(**fields)


def make_plant(
    A: ArrayLike,
    B: ArrayLike,
    C: ArrayLike,
    D: ArrayLike,
    Q: ArrayLike,
    R: ArrayLike,
    gamma: float,
    *,
    F0: ArrayLike | None = None,
    L: ArrayLike | None = None,
    X0: ArrayLike | None = None,
    name: str = "plant",
) -> HinfPlant:
    """Validate the data of (4.1)-(4.5) and return a :class:`HinfPlant`.

    Raises
    ------
    ShapeError, NotFiniteError
        Malformed or non-finite arrays, or sizes that do not fit together.
    NotPositiveDefiniteError
        ``Q`` not symmetric PSD, ``R`` not symmetric PD, ``X0`` not PSD, ``gamma <= 0``.
    RankDeficientError
        ``C`` does not have full row rank (the seed's standing assumption after 4.1).
    NotStabilizableError
        ``(A, B)`` is not stabilizable (Assumption 3).
    """
    A_ = as_square("A", A)
    n = A_.shape[0]
    if n == 0:
        raise ShapeError("A is 0x0; pass a plant with at least one state.")
    B_ = as_matrix("B", B, (n, None))
    D_ = as_matrix("D", D, (n, None))
    C_ = as_matrix("C", C, (None, n))
    if B_.shape[1] == 0 or D_.shape[1] == 0 or C_.shape[0] == 0:
        raise ShapeError("B, D and C need at least one column/row each (one input, one disturbance, one output).")
    m = B_.shape[1]
    Q_ = require_psd("Q", as_square("Q", Q, n))
    R_ = as_matrix("R", R)
    if R_.shape != (m, m):
        raise ShapeError(f"R must be {m}x{m} (one row per input; B is {n}x{m}) but is {R_.shape[0]}x{R_.shape[1]}.")
    R_ = require_pd("R", R_)
    g = as_positive_scalar("gamma", gamma)
    try:
        Cp = right_inverse(C_)
    except RankDeficientError as exc:
        raise RankDeficientError(
            f"{exc} The seed assumes a full-row-rank C (after eq. 4.1) so that C+ = C'(CC')^-1 exists "
            "for the OPFB gains K = F C+ (4.30)."
        ) from None
    require_stabilizable(A_, B_)
    F0_ = None if F0 is None else as_matrix("F0", F0, (m, n))
    L_ = None if L is None else as_matrix("L", L, (m, n))
    X0_ = np.eye(n) if X0 is None else require_psd("X0", as_square("X0", X0, n))
    return HinfPlant(A=readonly(A_), B=readonly(B_), C=readonly(C_), D=readonly(D_), Q=readonly(Q_), R=readonly(R_), gamma=g,
                     F0=None if F0_ is None else readonly(F0_), L=None if L_ is None else readonly(L_),
                     X0=readonly(X0_), Cplus=readonly(Cp), name=str(name))


def f16_lateral(rho: float | None = None, gamma: float | None = None) -> HinfPlant:
    """The seed's F-16 lateral example (4.56)-(4.57), ``rho = 0.3``, ``gamma = 2.5``, F0 of (4.60)."""
    Q, R = f16.weights(f16.RHO if rho is None else rho)
    return make_plant(f16.A, f16.B, f16.C, f16.D, Q, R, f16.GAMMA if gamma is None else gamma,
                      F0=f16.F0_SEED, name="f16-lateral")
