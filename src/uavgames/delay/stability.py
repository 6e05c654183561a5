"""Stability verdict of a linear delay system at one delay: stable, marginal or unstable.

:func:`stability_at` classifies the rightmost characteristic roots of
:mod:`uavgames.delay.roots` with a stated tolerance for "on the imaginary
axis" (:func:`axis_tolerance`), so that a root that is zero up to rounding -
e.g. ``s = 0`` of ``x' = J x - J x(t - tau)``, where ``Delta(0) = -J + J = 0``
for every delay - is reported as **marginal**, never as stable.

The tolerance
-------------
``tol = AXIS_RTOL * max(1, ||A0||_2 + w ||A1||_2)``, ``AXIS_RTOL = 1e-9``,
``w = 1`` (retarded) or ``w = tau`` (distributed).  A root with
``|Re s| <= tol`` is on the axis (marginal), ``Re s < -tol`` stable,
``Re s > tol`` unstable.  Why this size:

* **The scale.**  ``||A0|| + w ||A1||`` bounds ``|s|`` for every root with
  ``Re s >= 0`` (``|e^{-s tau}| <= 1``; distributed
  ``|(1 - e^{-s tau}) / s| <= tau``), so it is the size of the entries of
  ``Delta(s)`` near the axis; the tolerance is relative to it, so scaling
  time (``A -> c A``, ``tau -> tau / c``) scales it with the roots.
* **1e-9 is the level the root solver certifies.**  A refined root is
  accepted when ``sigma_min(Delta(s)) / (|s| + ||A0|| + |c(s)| ||A1||) <= 1e-9``
  (``uavgames.delay.roots._ACCEPT_RESIDUAL``): it is an exact root of a system
  perturbed by 1e-9 of the scale, so its real part is not known better than
  about that.  Claiming "stable" for ``Re s = -1e-12 scale`` would be a
  claim the solver never checked.
* **The delay margin lands inside it.**  :func:`~uavgames.delay.delay_margin`
  polishes a crossing by a secant on ``Re s(tau)`` until ``tau`` settles to
  1e-13 (relative) and accepts it only with ``|Re s| <= 1e-9 (1 + |s|)``; so
  at ``tau = delay_margin(...).tau`` the crossing root is on the axis to
  about 1e-14 and the verdict is marginal, as it must be.
* **Not eps.**  Simple roots are found to about ``1e-15 scale``, but a
  defective root of multiplicity ``k`` (the directed chains (2.59)/(2.60))
  only to ``eps^(1/k)`` by Newton (contour centroids bring it back to about
  1e-14); ``c * eps`` with a small ``c`` would call rounding noise "stable"
  or "unstable" on such systems.
* **Harmless when conservative.**  A decay rate below ``1e-9 * scale``
  (an e-folding time above ``1e9 / scale`` seconds, 30 years at scale 1) is
  reported as marginal: no stability that matters in practice is lost.

Besides the roots, ``s = 0`` is taken as a root when
``sigma_min(Delta(0)) <= tol`` (``Delta(0) = -(A0 + A1)``, distributed
``-(A0 + tau A1)``): a singular ``Delta(0)`` up to a backward error of the
tolerance, even if the eigenvalue solver places the zero eigenvalue of a
non-normal matrix a little off 0.

The tolerance is not a bound on the error of an ill-conditioned root; a root
whose real part is within its own error of ``+-tol`` may fall on either side.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from uavgames.delay._common import ComplexArray, FloatArray, _pair, validate_tau
from uavgames.delay._structure import _norm2, _sigma_min
from uavgames.delay.roots import rightmost_roots

__all__ = ["Stability", "StabilityResult", "stability_at", "axis_tolerance", "classify_abscissa", "AXIS_RTOL"]

#: Relative tolerance of "on the imaginary axis": ``|Re s| <= AXIS_RTOL * max(1, ||A0|| + w ||A1||)``
#: is marginal (see the module docstring for why 1e-9).
AXIS_RTOL = 1e-9


class Stability(Enum):
    """Verdict at one delay: every root has ``Re s < -tol`` / some ``|Re s| <= tol`` and none
    ``> tol`` / some ``Re s > tol``."""

    STABLE = "stable"
    MARGINAL = "marginal"
    UNSTABLE = "unstable"


def _scale(A0: FloatArray, A1: FloatArray | None, tau: float, distributed: bool) -> float:
    """``max(1, ||A0||_2 + w ||A1||_2)`` (``w = 1`` retarded, ``tau`` distributed; no ``A1``: ``||A0||``)."""
    w = tau if distributed else 1.0
    n1 = 0.0 if A1 is None else _norm2(A1)
    return max(1.0, _norm2(A0) + w * n1)


def _tol(A0: FloatArray, A1: FloatArray | None, tau: float, distributed: bool) -> float:
    """The axis tolerance (reads ``AXIS_RTOL`` at call time, so setting it on this module takes effect)."""
    return AXIS_RTOL * _scale(A0, A1, tau, distributed)


def axis_tolerance(A0: ArrayLike, A1: ArrayLike, tau: float = 0.0, distributed: bool = False) -> float:
    """``AXIS_RTOL * max(1, ||A0||_2 + w ||A1||_2)`` (``w = 1`` retarded, ``tau`` distributed).

    A root with ``|Re s|`` at most this is on the imaginary axis (marginal).
    At ``tau = 0`` of the distributed form this is ``AXIS_RTOL * max(1, ||A0||)``
    (the system is ``x' = A0 x``).
    """
    A0m, A1m = _pair(A0, A1)
    tau = validate_tau(tau)
    return _tol(A0m, A1m, tau, bool(distributed))


def classify_abscissa(abscissa: float, tol: float) -> Stability:
    """The verdict of a largest real part: ``> tol`` unstable, ``>= -tol`` marginal, else stable."""
    if not math.isfinite(abscissa) and not abscissa < 0:
        return Stability.UNSTABLE  # +inf or nan: nothing certifies stability
    if abscissa > tol:
        return Stability.UNSTABLE
    if abscissa >= -tol:
        return Stability.MARGINAL
    return Stability.STABLE


def _zero_is_root(A0: FloatArray, A1: FloatArray, tau: float, distributed: bool, tol: float) -> bool:
    """``sigma_min(Delta(0)) <= tol``: ``Delta(0) = -(A0 + A1)``, distributed ``-(A0 + tau A1)``."""
    D0 = A0 + (tau if distributed else 1.0) * A1
    return bool(_sigma_min(D0) <= tol)


@dataclass(frozen=True)
class StabilityResult:
    """Verdict of :func:`stability_at`.

    Attributes
    ----------
    verdict : Stability
    rightmost : ndarray of complex
        The rightmost roots (:func:`~uavgames.delay.rightmost_roots`), sorted by real part, descending.
    abscissa : float
        Largest real part among them (``0.0`` when only ``zero_is_root`` made it marginal and the
        computed roots are all left of ``-tol``).
    tol : float
        The axis tolerance used (:func:`axis_tolerance`).
    on_axis : ndarray of complex
        The roots with ``|Re s| <= tol``.
    zero_is_root : bool
        ``sigma_min(Delta(0)) <= tol``: ``s = 0`` is a root up to the tolerance (retarded: for
        every delay, since ``Delta(0) = -(A0 + A1)`` does not depend on ``tau``).
    """

    verdict: Stability
    rightmost: ComplexArray
    abscissa: float
    tol: float
    on_axis: ComplexArray
    zero_is_root: bool
    tau: float
    distributed: bool
    message: str

    @property
    def stable(self) -> bool:
        return self.verdict is Stability.STABLE

    def to_dict(self) -> dict[str, Any]:
        return {
            "verdict": self.verdict.value,
            "rightmost": [[float(z.real), float(z.imag)] for z in self.rightmost],
            "abscissa": self.abscissa,
            "tol": self.tol,
            "on_axis": [[float(z.real), float(z.imag)] for z in self.on_axis],
            "zero_is_root": self.zero_is_root,
            "tau": self.tau,
            "distributed": self.distributed,
            "message": self.message,
        }


def stability_at(
    A0: ArrayLike,
    A1: ArrayLike,
    tau: float,
    distributed: bool = False,
    *,
    count: int = 6,
    max_nodes: int = 120,
    rtol: float = 1e-7,
    method: str = "auto",
) -> StabilityResult:
    """Stable, marginal or unstable at the delay ``tau``, with the stated axis tolerance.

    ``x' = A0 x + A1 x(t - tau)`` (or, distributed, ``x' = A0 x + A1 int_{-tau}^0 x(t+s) ds``) is

    * ``UNSTABLE`` if a root has ``Re s > tol``;
    * ``MARGINAL`` if none does but a root has ``|Re s| <= tol``, or ``Delta(0)`` is singular to
      within ``tol`` (``s = 0`` is a root; retarded: ``det(A0 + A1) = 0``, a root for **every**
      delay; distributed: ``det(A0 + tau A1) = 0``);
    * ``STABLE`` otherwise (every root ``Re s < -tol``: asymptotically stable).

    ``tol = axis_tolerance(A0, A1, tau, distributed)``; the module docstring says why.

    Parameters
    ----------
    A0, A1 : array_like, shape (n, n)
    tau : float
        Delay [s], ``>= 0``.
    distributed : bool, default False
    count, max_nodes, rtol, method
        Passed to :func:`~uavgames.delay.rightmost_roots` (the roots are the same as its).

    Returns
    -------
    StabilityResult

    Raises
    ------
    ShapeError, NotFiniteError, DelayError, ConvergenceError
        As :func:`~uavgames.delay.rightmost_roots`.
    """
    A0m, A1m = _pair(A0, A1)
    tau = validate_tau(tau)
    dist = bool(distributed)
    roots = rightmost_roots(A0m, A1m, tau, dist, count, max_nodes=max_nodes, rtol=rtol, method=method)
    tol = _tol(A0m, A1m, tau, dist)
    zero = _zero_is_root(A0m, A1m, tau, dist, tol)
    alpha = float(np.max(roots.real)) if roots.size else -math.inf
    eff = max(alpha, 0.0) if zero else alpha  # s = 0 is a root: at least marginal
    verdict = classify_abscissa(eff, tol)
    on_axis = roots[np.abs(roots.real) <= tol]
    what = "A0 + A1" if not dist else "A0 + tau A1"
    if verdict is Stability.UNSTABLE:
        msg = f"unstable at tau = {tau:.6g}: rightmost root real part {alpha:.6g} > tol {tol:.3g}"
    elif verdict is Stability.MARGINAL:
        msg = (f"marginal at tau = {tau:.6g}: {on_axis.size} root(s) with |Re s| <= tol {tol:.3g}"
               + (f"; {what} is singular (s = 0 is a root"
                  + (" for every delay)" if not dist else ")") if zero else "")
               + ": not asymptotically stable")
    else:
        msg = f"stable at tau = {tau:.6g}: every root has Re s <= {alpha:.6g} < -tol {-tol:.3g}"
    return StabilityResult(verdict, roots, float(eff), float(tol), on_axis, zero, tau, dist, msg)
