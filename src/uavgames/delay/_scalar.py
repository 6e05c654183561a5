"""Closed forms for the scalar retarded equation ``s = lam + mu e^{-s tau}`` (complex ``lam, mu``).

What a ``'pair'`` part of :mod:`uavgames.delay._structure` reduces to:

* **roots** (Lambert W): ``(s - lam) tau e^{(s - lam) tau} = mu tau e^{-lam tau}``, so
  ``s_k = lam + W_k(mu tau e^{-lam tau}) / tau`` over the branches ``k`` of the Lambert W function,
  polished by Newton on ``f(s) = s - lam - mu e^{-s tau}``.  The rightmost root is on the
  principal branch and ``Re s_k`` decreases with ``|k|`` (Shinozaki and Mori, Automatica 42, 2006);
  the branches ``|k| <= count + 2`` are taken, so the ``count`` rightmost roots are among them.
  ``mu = 0``: the single root ``lam``.
* **crossings**: ``s = j w`` is a root iff ``|j w - lam| = |mu|``, i.e.
  ``w = Im lam +- sqrt(|mu|^2 - (Re lam)^2)``; then ``e^{-j w tau} = (j w - lam) / mu``, so the
  smallest delay is ``tau = ((-arg((j w - lam) / mu)) mod 2 pi) / w`` (``w > 0``; the conjugate
  pair gives the negative frequencies).
* **Theorem 3's radius**: ``rho(w) = |mu| / |j w - lam|``, largest on ``w > 0`` at ``w = Im lam``
  (value ``|mu| / |Re lam|``) when ``Im lam > 0``, else as ``w -> 0`` (``|mu| / |lam|``).
"""

from __future__ import annotations

import cmath
import math

import numpy as np
from scipy.special import lambertw

#: Above this ``|Re(lam) tau|`` the argument ``mu tau e^{-lam tau}`` over- or underflows: no closed form.
_EXP_LIMIT = 600.0


def _polish(lam: complex, mu: complex, tau: float, s: complex) -> complex:
    """A few Newton steps on ``f(s) = s - lam - mu e^{-s tau}``; keeps the best iterate."""
    best, fbest = s, abs(s - lam - mu * cmath.exp(-s * tau))
    for _ in range(4):
        e = mu * cmath.exp(-s * tau)
        f = s - lam - e
        d = 1.0 + tau * e
        if d == 0:
            break
        s = s - f / d
        fs = abs(s - lam - mu * cmath.exp(-s * tau))
        if fs < fbest:
            best, fbest = s, fs
        else:
            break
    return best


def scalar_roots(lam: complex, mu: complex, tau: float, count: int) -> list[complex] | None:
    """The rightmost roots (at least ``count``, fewer only for ``mu = 0``) of ``s = lam + mu e^{-s tau}``;
    None when the closed form would over- or underflow."""
    lam, mu = complex(lam), complex(mu)
    if mu == 0:
        return [lam]
    if abs(lam.real * tau) > _EXP_LIMIT or tau <= 0:
        return None
    z = mu * tau * cmath.exp(-lam * tau)
    if not (math.isfinite(z.real) and math.isfinite(z.imag)) or z == 0:
        return None
    K = count + 2
    out = []
    for k in range(-K, K + 1):
        w = complex(lambertw(z, k))
        if not (math.isfinite(w.real) and math.isfinite(w.imag)):
            continue
        out.append(_polish(lam, mu, tau, lam + w / tau))
    return out


def pair_roots(lam: np.ndarray, mu: np.ndarray, tau: float, count: int) -> list[complex] | None:
    """Roots of a pair part: 1 x 1 (real ``lam, mu``; self-conjugate roots) or 2 x 2 (``lam[0]``
    with ``Im > 0`` and its conjugate: the roots of ``lam[0]`` and their conjugates)."""
    if lam.size == 1:
        r = scalar_roots(complex(lam[0]), complex(mu[0]), tau, count)
        if r is None:
            return None
        out = []
        for z in r:  # real coefficients: keep Im >= 0, mirror the rest
            if abs(z.imag) <= 1e-12 * (1.0 + abs(z)):
                out.append(complex(z.real, 0.0))
            elif z.imag > 0:
                out += [z, z.conjugate()]
        return out
    r = scalar_roots(complex(lam[0]), complex(mu[0]), tau, count)
    if r is None:
        return None
    return list(r) + [z.conjugate() for z in r]


#: relative size of ``|mu|^2 - (Re lam)^2`` below which it counts as 0 (a tangency, see pair_crossings)
TANGENT_RTOL = 1e-12


def pair_crossings(lam: np.ndarray, mu: np.ndarray) -> list[tuple[float, float]]:
    """First-branch crossings ``(tau, w)``, ``w > 0``, of every eigenvalue pair ``(lam_i, mu_i)``."""
    out = []
    for lc, mc in zip(lam, mu):
        lc, mc = complex(lc), complex(mc)
        if mc == 0:
            continue
        disc = abs(mc) ** 2 - lc.real ** 2
        if disc < -TANGENT_RTOL * (abs(mc) ** 2 + lc.real ** 2):
            continue
        # |mu| = |Re lam| up to rounding (e.g. eigenvalues -1 +- 3j computed as -1.0000000000000002 +- 3j): the
        # root touches the axis at w = Im lam; that is a crossing (a root on the axis), not delay independence
        r = math.sqrt(max(disc, 0.0))
        ws = {lc.imag + r, lc.imag - r}
        for w in ws:
            if w <= 1e-12 * (1.0 + abs(lc) + abs(mc)):
                continue
            th = (-cmath.phase((1j * w - lc) / mc)) % (2.0 * math.pi)
            out.append((th / w, w))
    return out


def pair_sup(lam: np.ndarray, mu: np.ndarray, lo: float, hi: float) -> tuple[float, float]:
    """``max_{w in [lo, hi]} max_i |mu_i| / |j w - lam_i|`` and where (inf at an eigenvalue on the axis)."""
    best, wbest = 0.0, lo
    for lc, mc in zip(lam, mu):
        lc, mc = complex(lc), complex(mc)
        if mc == 0:
            continue
        w = min(max(lc.imag, lo), hi)
        d = abs(1j * w - lc)
        v = math.inf if d == 0 else abs(mc) / d
        if v > best:
            best, wbest = v, w
    return best, wbest


def pair_rho0(lam: np.ndarray, mu: np.ndarray) -> float:
    """``rho(A0^-1 A1)`` of a pair part: ``max |mu / lam|`` (inf when some ``lam = 0``)."""
    best = 0.0
    for lc, mc in zip(lam, mu):
        if lc == 0:
            return math.inf  # A0 singular (as np.linalg.solve(A0, A1) failing)
        best = max(best, abs(complex(mc) / complex(lc)))
    return best
