"""Critical attenuation levels (seed section 4.1 after 4.3, end of section 4.4).

Two definitions the seed mixes:

* :func:`gamma_star_gare`: the smallest ``gamma`` for which the GARE (4.14)
  has a stabilizing positive semidefinite solution (bisection; each trial is
  :func:`uavgames.linalg.solve_gare` with its residual/PSD/Hurwitz checks).
  This is the ``gamma*`` of the state-feedback game, below which no
  design of this chapter exists.
* :func:`gamma_star_sufficient`: the smallest ``gamma`` with
  ``B R^-1 B' >= c gamma^-2 D D'`` (``c = 2``: Corollary 1, the condition
  Algorithms 1-2 ask for; ``c = 1``: Theorem 6), in closed form
  ``gamma^2 = c lambda_max(D' W^+ D)`` with ``W = B R^-1 B'``, or ``inf``
  when ``range D`` is not inside ``range B`` (then no gamma satisfies it).

:func:`critical_levels` also reports the L2 gain actually achieved by the Nash
OPFB loop and the smallest ``gamma`` whose Nash OPFB loop has L2 gain
``<= gamma``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from uavgames.core.jsonio import to_jsonable
from uavgames.errors import RiccatiError
from uavgames.hinf.certificate import l2_gain, performance_output
from uavgames.hinf.plant import HinfPlant
from uavgames.linalg import solve_gare

__all__ = ["gamma_star_gare", "gamma_star_sufficient", "CriticalLevels", "critical_levels", "gare_feasible"]


def gare_feasible(A, B, Q, R, D, gamma: float) -> bool:
    """True if the GARE (4.14) has a verified stabilizing PSD solution at ``gamma``."""
    try:
        solve_gare(A, B, Q, R, D, gamma)
    except RiccatiError:
        return False
    return True


def gamma_star_gare(
    A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: ArrayLike, D: ArrayLike, *, rtol: float = 1e-10,
) -> tuple[float, float]:
    """Bracket ``(lo, hi)`` of the GARE critical level: infeasible at ``lo``, feasible at ``hi``.

    ``hi - lo <= rtol * hi``.  ``lo = 0`` when every tried ``gamma`` down to
    ``1e-12 hi`` is feasible (e.g. ``D = 0``).

    Raises
    ------
    RiccatiError
        No feasible gamma up to 1e12 (the GARE has no stabilizing PSD solution even without
        disturbance weight; check detectability of (Q, A)).
    """
    hi = 1.0
    while not gare_feasible(A, B, Q, R, D, hi):
        hi *= 4.0
        if hi > 1e12:
            raise RiccatiError(
                "gamma_star_gare: the GARE has no stabilizing PSD solution for any gamma up to 1e12; "
                "check that (Q, A) is detectable (add a small multiple of I to Q)."
            )
    lo = hi / 4.0
    while gare_feasible(A, B, Q, R, D, lo):
        hi = lo
        lo /= 4.0
        if lo < 1e-12:
            return 0.0, hi
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if gare_feasible(A, B, Q, R, D, mid):
            hi = mid
        else:
            lo = mid
    return lo, hi


def gamma_star_sufficient(B: ArrayLike, R: ArrayLike, D: ArrayLike, factor: float = 2.0) -> float:
    """Smallest gamma with ``B R^-1 B' >= factor gamma^-2 D D'`` (``inf`` if none)."""
    B = np.asarray(B, float)
    D = np.asarray(D, float)
    W = B @ np.linalg.solve(np.asarray(R, float), B.T)
    W = 0.5 * (W + W.T)
    Wp = np.linalg.pinv(W, rcond=1e-12, hermitian=True)
    off = D - W @ (Wp @ D)  # component of D outside range(W) = range(B)
    if np.linalg.norm(off) > 1e-10 * max(1.0, float(np.linalg.norm(D))):
        return float("inf")
    lam = float(np.max(np.linalg.eigvalsh(D.T @ Wp @ D)))
    return float(np.sqrt(factor * max(lam, 0.0)))


@dataclass(frozen=True)
class CriticalLevels:
    """The critical attenuation levels of a plant.

    Attributes
    ----------
    gare : float
        Upper end of the GARE bracket: smallest gamma with a stabilizing PSD GARE solution.
    gare_bracket : (float, float)
    sufficient : float
        Smallest gamma with ``B R^-1 B' >= 2 gamma^-2 D D'`` (Algorithms 1-2, Corollary 1).
    theorem6 : float
        Smallest gamma with ``B R^-1 B' >= gamma^-2 D D'`` (Theorem 6).
    opfb_l2_gain : float or None
        L2 gain of the Nash OPFB loop ``u = -K y`` at the plant's gamma (None if that loop is unstable).
    opfb_crossing : float or None
        Smallest gamma (bisection on [gare, plant gamma]) whose Nash OPFB loop has L2 gain <= gamma.
    """

    gare: float
    gare_bracket: tuple[float, float]
    sufficient: float
    theorem6: float
    opfb_l2_gain: float | None
    opfb_crossing: float | None

    def to_dict(self) -> dict:
        """The levels as plain values; a level that does not exist (or is infinite) is ``None``."""
        return to_jsonable({
            "gamma_star": self.gare,
            "gamma_star_bracket": [self.gare_bracket[0], self.gare_bracket[1]],
            "gamma_star_kleinman": self.sufficient,
            "gamma_star_theorem6": self.theorem6,
            "opfb_l2_gain": self.opfb_l2_gain,
            "opfb_crossing": self.opfb_crossing,
        })


def _opfb_gain(plant: HinfPlant, gamma: float) -> float:
    sol = solve_gare(plant.A, plant.B, plant.Q, plant.R, plant.D, gamma)
    Kx = sol.K @ plant.Cplus @ plant.C
    return l2_gain(plant.A - plant.B @ Kx, plant.D, performance_output(plant.Q, plant.R, Kx))


def critical_levels(plant: HinfPlant, *, rtol: float = 1e-10) -> CriticalLevels:
    """All critical levels of ``plant`` (see the module docstring)."""
    lo, hi = gamma_star_gare(plant.A, plant.B, plant.Q, plant.R, plant.D, rtol=rtol)
    suff = gamma_star_sufficient(plant.B, plant.R, plant.D, 2.0)
    thm6 = gamma_star_sufficient(plant.B, plant.R, plant.D, 1.0)
    opfb = None
    cross = None
    if plant.gamma > hi:
        g = _opfb_gain(plant, plant.gamma)
        opfb = g if np.isfinite(g) else None
        if opfb is not None and opfb <= plant.gamma:
            a = hi * (1 + 1e-6)
            if _opfb_gain(plant, a) <= a:
                cross = a
            else:
                b = plant.gamma
                while b - a > 1e-8 * b:
                    mid = 0.5 * (a + b)
                    if _opfb_gain(plant, mid) <= mid:
                        b = mid
                    else:
                        a = mid
                cross = b
    return CriticalLevels(gare=hi, gare_bracket=(lo, hi), sufficient=suff, theorem6=thm6,
                          opfb_l2_gain=opfb, opfb_crossing=cross)
