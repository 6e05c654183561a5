"""Delay margin: the smallest delay at which a characteristic root reaches the imaginary axis.

:func:`delay_margin` finds it from the crossing condition (a frequency sweep
of :mod:`uavgames.delay.frequency`), polishes it on the roots of
:mod:`uavgames.delay.roots` and verifies it by the rightmost roots just
below and above.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike
from scipy.optimize import minimize_scalar

from uavgames.delay._common import ComplexArray, FloatArray, _pair
from uavgames.delay._scalar import pair_crossings
from uavgames.delay._structure import _abscissa, _norm2, _Part, _parts, _sigma_min, check_method
from uavgames.delay.frequency import _grid, _omega_range, _Sweep
from uavgames.delay.roots import _Char, _contour_moments, characteristic_roots
from uavgames.delay.stability import _tol

__all__ = ["delay_margin", "DelayMarginResult", "MARGINAL_MODULUS"]


@dataclass(frozen=True)
class DelayMarginResult:
    """Delay margin of a retarded or distributed-delay system.

    Attributes
    ----------
    tau : float
        Smallest ``tau >= 0`` with a root on the imaginary axis; ``inf`` when
        there is none (stable independent of delay); ``0.0`` when the system is
        not asymptotically stable already at ``tau = 0`` - unstable, or marginal:
        a root within the axis tolerance of :func:`~uavgames.delay.axis_tolerance`
        (``stable_at_zero`` is then False).
    omega : float
        Crossing frequency [rad/s] (``0.0`` for a real root through ``s = 0``,
        ``nan`` when ``tau`` is inf or the system is unstable at 0).
    crossings : tuple of (tau, omega)
        Every crossing found (first branch ``w tau = arg mu`` at each
        frequency; later branches are ``tau + 2 pi k / omega``), sorted; the
        ones more than 2 % above the smallest are estimates to about 1e-4.
    verified_below, verified_above : bool or None
        Rightmost root real part < 0 at ``tau (1 - 2e-3)`` / > 0 at
        ``tau (1 + 2e-3)`` (None when not applicable).
    method : str
        ``'frequency-sweep'``, ``'scan'`` (fallback: a crossing found by
        scanning the rightmost root), ``'unstable-at-zero'``, ``'marginal-at-zero'``
        (rightmost root at ``tau = 0`` within the axis tolerance, or ``Delta(0)`` singular).
    zero_root_for_every_tau : bool
        ``s = 0`` is a characteristic root for every delay, so the system is
        marginal at best for all ``tau``: retarded ``det(A0 + A1) = 0``
        (``Delta(0) = -(A0 + A1)`` does not depend on ``tau``), distributed
        ``det(A0 + tau A1) = 0`` identically in ``tau``; "singular" means
        ``sigma_min <= `` the axis tolerance.  The margin is then 0.
    paths : tuple of str
        Per decoupled factor of ``det Delta``, how its crossings were found:
        ``'closed-form'`` (a commuting eigenvalue pair, retarded) or ``'sweep'``.
    """

    tau: float
    omega: float
    stable_at_zero: bool
    delay_independent: bool
    crossings: tuple[tuple[float, float], ...]
    verified_below: bool | None
    verified_above: bool | None
    method: str
    distributed: bool
    message: str
    zero_root_for_every_tau: bool = False
    paths: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return {
            "delay_margin_s": None if math.isinf(self.tau) else self.tau,
            "omega": None if not math.isfinite(self.omega) else self.omega,
            "stable_at_zero": self.stable_at_zero,
            "delay_independent": self.delay_independent,
            "crossings": [list(c) for c in self.crossings],
            "verified_below": self.verified_below,
            "verified_above": self.verified_above,
            "method": self.method,
            "distributed": self.distributed,
            "message": self.message,
            "zero_root_for_every_tau": self.zero_root_for_every_tau,
        }


#: A crossing whose eigenvalue modulus stays within this of 1 across its grid bracket is not
#: resolved above rounding (e.g. a defective eigenvalue hugging the unit circle as w -> 0 in the
#: boundary case beta = 1); it is reported as marginal, not as a crossing.
MARGINAL_MODULUS = 1e-6
#: Sub-intervals per level of the batched bracketing (k-section) of a crossing frequency.
_SECTIONS = 16


class _Crossings:
    """Search for the frequencies where an eigenvalue ``mu(w)`` of one sweep has modulus 1.

    ``found`` collects ``(w, mu)`` per crossing eigenvalue, ``marginal`` the
    frequencies of unresolved brackets, ``brackets`` the coarse (1e-4)
    brackets of a change in the number of eigenvalues outside the unit circle.
    """

    def __init__(self, sw: _Sweep, batched: bool = True) -> None:
        self.sw = sw
        #: batched grid evaluation and k-section (method='auto'); else one frequency at a time and
        #: plain bisection, exactly the reference path of before
        self.batched = batched
        self.sections = _SECTIONS if batched else 2
        self.cache: dict[float, ComplexArray] = {}
        self.found: list[tuple[float, complex]] = []
        self.marginal: list[float] = []
        self.brackets: list[tuple[float, float, int, int]] = []

    def eig(self, w: float) -> ComplexArray:
        if w not in self.cache:
            self.cache[w] = self.sw.eig(w)
        return self.cache[w]

    def prefetch(self, ws: FloatArray) -> None:
        """Evaluate the sweep at all of ``ws`` in one batch (:meth:`_Sweep.eig_many`)."""
        new = [float(w) for w in ws if float(w) not in self.cache]
        if new and self.batched:
            for w, mu in zip(new, self.sw.eig_many(np.array(new))):
                self.cache[w] = mu

    def count(self, w: float) -> int:
        return int(np.sum(np.abs(self.eig(w)) > 1.0))

    def dist(self, w: float) -> float:
        mu = self.eig(w)
        return float(np.min(np.abs(np.abs(mu) - 1.0))) if mu.size else math.inf

    def record(self, w: float, ranks: range | None = None) -> None:
        """The eigenvalue(s) of modulus rank ``ranks`` (descending) at ``w``: the ones that cross."""
        mu = self.eig(w)
        if ranks is None:  # a tangency: the eigenvalue closest to the circle
            self.found.append((w, complex(mu[int(np.argmin(np.abs(np.abs(mu) - 1.0)))])))
            return
        order = np.argsort(-np.abs(mu), kind="stable")
        for k in ranks:
            self.found.append((w, complex(mu[order[k]])))

    def bisect(self, lo: float, hi: float, clo: int, chi: int, depth: int = 0, rtol: float = 1e-4,
               out: list | None = None) -> None:
        if clo == chi:
            return
        if hi / lo - 1.0 < rtol or depth > 60:
            (self.brackets if out is None else out).append((lo, hi, clo, chi))
            return
        # k-section: _SECTIONS - 1 interior points in one batch, then every sub-interval across
        # which the count changes (a bisection that never loses a change between two points)
        if self.sections == 2:
            ws = np.array([lo, math.sqrt(lo * hi), hi])
        else:
            ws = np.geomspace(lo, hi, self.sections + 1)
            ws[0], ws[-1] = lo, hi
            self.prefetch(ws[1:-1])
        cs = [clo] + [self.count(float(w)) for w in ws[1:-1]] + [chi]
        for i in range(self.sections):
            self.bisect(float(ws[i]), float(ws[i + 1]), cs[i], cs[i + 1], depth + 1, rtol, out)

    def resolved(self, wa: float, wb: float, ca: int, cb: int) -> bool:
        """The eigenvalue(s) that cross (ranks min(ca,cb)..max(ca,cb)-1 by modulus) leave the
        unit circle by more than MARGINAL_MODULUS at one end of the bracket."""
        ma = np.sort(np.abs(self.eig(wa)))[::-1]
        mb = np.sort(np.abs(self.eig(wb)))[::-1]
        ks = range(min(ca, cb), max(ca, cb))
        return any(max(abs(ma[k] - 1.0), abs(mb[k] - 1.0)) > MARGINAL_MODULUS for k in ks)

    def grid_brackets(self, ws: FloatArray, counts: list[int]) -> None:
        """Bisect (to 1e-4) every grid interval across which the count changes; mark unresolved ones."""
        for i in range(len(ws) - 1):
            if counts[i] == counts[i + 1]:
                continue
            if self.resolved(float(ws[i]), float(ws[i + 1]), counts[i], counts[i + 1]):
                self.bisect(float(ws[i]), float(ws[i + 1]), counts[i], counts[i + 1])
            else:
                self.marginal.append(float(math.sqrt(ws[i] * ws[i + 1])))

    def tangencies(self, ws: FloatArray, counts: list[int], dists: list[float]) -> None:
        """Tangencies / double crossings inside one grid interval (local minima of ``min ||mu| - 1|``)."""
        for i in range(1, len(ws) - 1):
            if counts[i - 1] == counts[i] == counts[i + 1] and dists[i] <= dists[i - 1] \
                    and dists[i] <= dists[i + 1] and dists[i] < 0.05 \
                    and min(dists[i - 1], dists[i + 1]) > MARGINAL_MODULUS:
                lo, hi = math.log(ws[i - 1]), math.log(ws[i + 1])
                res = minimize_scalar(lambda u: self.dist(math.exp(u)), bounds=(lo, hi), method="bounded",
                                      options={"xatol": 1e-12})
                wm = math.exp(float(res.x))
                cm = self.count(wm)
                if cm == counts[i]:
                    # two crossings inside the interval: the minimum of ||mu| - 1| is one of them, found
                    # only to the minimizer's tolerance (about sqrt(eps) |ln w|), maybe on the near side
                    h = 4.0 * (1.5e-8 * abs(float(res.x)) + 1e-12)
                    for wp in (wm * math.exp(-h), wm * math.exp(h)):
                        cp = self.count(wp)
                        if cp != counts[i]:
                            wm, cm = wp, cp
                            break
                if cm != counts[i]:
                    self.bisect(float(ws[i - 1]), wm, counts[i - 1], cm)
                    self.bisect(wm, float(ws[i + 1]), cm, counts[i + 1])
                elif self.dist(wm) < 1e-9:
                    self.record(wm)

    def refine(self) -> None:
        """Coarse brackets (1e-4): estimate ``tau = arg(mu) / w``; refine to 1e-8 only those that can
        be the smallest (the secant polish in delay_margin does the rest)."""
        est = []
        for lo, hi, clo, chi in self.brackets:
            w = math.sqrt(lo * hi)
            mu = self.eig(w)
            order = np.argsort(-np.abs(mu), kind="stable")
            th = [float(np.angle(mu[order[k]])) % (2 * np.pi) for k in range(min(clo, chi), max(clo, chi))]
            wrap = any(t < 1e-2 or t > 2 * np.pi - 1e-2 for t in th)
            est.append((min(th) / w if not wrap else 0.0, lo, hi, clo, chi))
        if not est:
            return
        tmin = min(e[0] for e in est if e[0] > 0) if any(e[0] > 0 for e in est) else 0.0
        for t, lo, hi, clo, chi in est:
            if t <= 1.02 * tmin:
                fine: list = []
                self.bisect(lo, hi, clo, chi, rtol=1e-8, out=fine)
                for a, b, ca, cb in fine:
                    self.record(math.sqrt(a * b), range(min(ca, cb), max(ca, cb)))
            else:
                self.record(math.sqrt(lo * hi), range(min(clo, chi), max(clo, chi)))


def _unit_crossings(sw: _Sweep, ws: FloatArray, batched: bool = True
                    ) -> tuple[list[tuple[float, complex]], list[float]]:
    """Frequencies where an eigenvalue of the sweep matrix has modulus 1, with that eigenvalue;
    and the frequencies of unresolved (marginal) brackets."""
    if sw.r == 0:
        return [], []
    cr = _Crossings(sw, batched)
    cr.prefetch(ws)
    counts = [cr.count(float(w)) for w in ws]
    dists = [cr.dist(float(w)) for w in ws]
    cr.grid_brackets(ws, counts)
    cr.tangencies(ws, counts, dists)
    cr.refine()
    return cr.found, cr.marginal


def _polish_crossing(A0: FloatArray, A1: FloatArray, dist: bool, tau0: float, w0: float) -> tuple[float, float]:
    """Refine a crossing ``(tau0, w0)`` by a secant iteration on ``Re s(tau) = 0``.

    ``s(tau)`` is the centroid of the roots inside a small circle around
    ``j w0`` (contour integrals, so a multiple or defective root - e.g. the
    directed chain (2.59), where ``L + G`` is a Jordan block - is as accurate
    as a simple one).  Returns the input when the iteration does not settle.
    """
    if w0 <= 0 or not math.isfinite(tau0) or tau0 <= 0:
        return tau0, w0
    r = 1e-3 * (1.0 + w0)

    def root(t: float, c: complex) -> complex:
        m, z, _ = _contour_moments(_Char(A0, A1, t, dist), c, r)
        return z if math.isfinite(m) else complex(math.nan)

    t0, t1 = tau0, tau0 * (1 + 1e-6)
    z0 = root(t0, 1j * w0)
    z1 = root(t1, z0) if np.isfinite(z0) else complex(math.nan)
    for _ in range(12):
        if not (np.isfinite(z0) and np.isfinite(z1)) or z1.real == z0.real:
            break
        t2 = t1 - z1.real * (t1 - t0) / (z1.real - z0.real)
        if not (0 < t2 and abs(t2 - tau0) <= 1e-2 * tau0):
            break
        z2 = root(t2, z1)
        t0, z0, t1, z1 = t1, z1, t2, z2
        if np.isfinite(z1) and abs(t1 - t0) <= 1e-13 * t1:
            break
    if np.isfinite(z1) and abs(z1.real) <= 1e-9 * (1.0 + abs(z1)) and abs(t1 - tau0) <= 1e-2 * tau0:
        return float(t1), float(abs(z1.imag))
    return tau0, w0


#: The sentence appended to a margin-0 message when ``s = 0`` is a root for every delay.
_EVERY = "; s = 0 is a characteristic root for every delay (Delta(0) singular): marginal at best for all tau"


def _zero_root_for_every_tau(A0: FloatArray, A1: FloatArray, dist: bool) -> bool:
    """``s = 0`` is a root for every delay: ``sigma_min(Delta(0))`` within the axis tolerance.

    Retarded: ``Delta(0) = -(A0 + A1)``.  Distributed: ``Delta(0) = -(A0 + tau A1)``, and
    ``det(A0 + tau A1)`` is a polynomial of degree ``<= n`` in ``tau``, so it vanishes
    identically iff it vanishes at ``n + 1`` distinct delays (``tau_k = k t``, ``k = 0..n``,
    with ``t = max(1, ||A0||) / ||A1||`` so that both terms have the same size).
    """
    if not dist:
        tol = _tol(A0, A1, 0.0, False)
        return bool(_sigma_min(A0 + A1) <= tol)
    n1 = _norm2(A1)
    t = max(1.0, _norm2(A0)) / n1 if n1 > 0 else 1.0
    for k in range(A0.shape[0] + 1):
        tau = k * t
        tol = _tol(A0, A1, tau, True)
        if _sigma_min(A0 + tau * A1) > tol:
            return False
    return True


def _at_zero(A0: FloatArray, A1: FloatArray, dist: bool) -> DelayMarginResult | None:
    """The margin-0 result when the system is not asymptotically stable at ``tau = 0``
    (with the axis tolerance), else None."""
    every = _zero_root_for_every_tau(A0, A1, dist)
    what = "A0" if dist else "A0 + A1"
    M0 = A0 if dist else A0 + A1  # the system at tau = 0 is x' = M0 x
    a_zero = _abscissa(M0)
    tol = _tol(A0, A1, 0.0, dist)
    # as stability_at at tau = 0 (retarded: that is the test of ``every``, M0 = A0 + A1)
    singular = every or (dist and bool(_sigma_min(M0) <= tol))
    if a_zero > tol:
        return DelayMarginResult(
            0.0, math.nan, False, False, (), None, None, "unstable-at-zero", dist,
            f"unstable at tau = 0 (rightmost eigenvalue real part {a_zero:.6g} > 0 of {what}, axis tolerance "
            f"{tol:.3g}); delay margin reported as 0" + (_EVERY if every else ""), every,
        )
    if a_zero >= -tol or singular:
        return DelayMarginResult(
            0.0, math.nan, False, False, (), None, None, "marginal-at-zero", dist,
            f"marginal at tau = 0 (rightmost eigenvalue real part {a_zero:.6g} of {what} within the axis tolerance "
            f"{tol:.3g}, or {what} singular): not asymptotically stable, delay margin reported as 0"
            + (_EVERY if every else ""), every,
        )
    return None



def _alpha(A0: FloatArray, A1: FloatArray, tau: float, distributed: bool, method: str = "auto") -> float:
    r = characteristic_roots(A0, A1, tau, distributed, count=2, method=method)
    return float(np.max(r.roots.real))


def delay_margin(
    A0: ArrayLike,
    A1: ArrayLike,
    distributed: bool = False,
    *,
    n_grid: int = 400,
    omega_min: float | None = None,
    omega_max: float | None = None,
    verify: bool = True,
    method: str = "auto",
) -> DelayMarginResult:
    """Smallest delay ``tau >= 0`` at which a characteristic root reaches the imaginary axis.

    Retarded (``x' = A0 x + A1 x(t - tau)``): ``s = j w`` is a root for some
    delay iff an eigenvalue ``mu`` of ``(j w I - A0)^-1 A1`` has ``|mu| = 1``;
    then ``tau = (arg mu mod 2 pi) / w`` (plus ``2 pi k / w``).  Distributed
    (``x' = A0 x + A1 int_{-tau}^0 x(t+s) ds``): the same with
    ``mu`` = eigenvalues of ``(w^2 I + j w A0 + A1)^-1 A1`` (the delay enters
    only through ``z = e^{-j w tau}``, linearly), plus real roots through
    ``s = 0`` at the ``tau > 0`` with ``det(A0 + tau A1) = 0``.

    The frequencies with ``|mu| = 1`` are bracketed on a log grid over
    ``[omega_min, omega_max]`` (``omega_max`` is a bound beyond which
    ``|mu| < 1``) by changes in the number of eigenvalues outside the unit
    circle, then bisected to 1e-4, and those whose delay can be the smallest to
    1e-8 (a bracket across which the crossing
    eigenvalue's modulus stays within ``MARGINAL_MODULUS`` = 1e-6 of 1 is not
    resolved above rounding and is only mentioned in ``message``: this is
    the boundary case ``beta = 1`` with a defective ``J`` whose eigenvalues
    are real); tangencies are searched at local minima of
    ``min ||mu| - 1|``.  The smallest crossings (within 2 %) are polished by a secant
    iteration on the real part of the root near ``j w`` (contour-integral
    centroid, robust for multiple roots).  The smallest candidate is checked with
    :func:`rightmost_roots` at ``tau (1 -+ 2e-3)``; if the system is not
    stable just below it, the margin is recomputed by scanning the rightmost
    root on ``[0, tau]`` and bisecting (``method = 'scan'``).

    ``method='auto'`` (default) uses the structure (:mod:`uavgames.delay._structure`): the
    crossings are those of the factors of ``det Delta`` - the strongly connected components of
    the pattern of ``A0 | A1`` and, within each, the commuting eigenvalue pairs ``(lam, mu)``
    of a simultaneous real Schur form - a retarded pair in closed form (``w = Im lam +-
    sqrt(|mu|^2 - Re(lam)^2)``, ``tau = ((-arg((j w - lam)/mu)) mod 2 pi) / w``, exact, not
    polished; frequencies below ``1e-6 * 1.05 (|lam| + |mu|)`` are not resolved above rounding
    and skipped, as the sweep's default range would), every other factor swept and polished on
    its own matrices; the verification uses the full system's rightmost roots.
    ``method='general'`` is the reference path (connected blocks, all swept, polished on the
    full matrices).

    At ``tau = 0`` the system is ``x' = (A0 + A1) x`` (distributed ``x' = A0 x``);
    it counts as stable there only if its spectral abscissa is below
    ``-tol`` (:func:`~uavgames.delay.axis_tolerance`) and ``s = 0`` is not a
    root for every delay (``zero_root_for_every_tau``); otherwise the margin
    is 0 (``method`` ``'unstable-at-zero'`` or ``'marginal-at-zero'``), never
    "delay independent".  E.g. ``x' = J x - J x(t - tau)`` (the seed form with
    ``beta = -1``) has ``Delta(0) = 0``: marginal for every delay, margin 0.

    Returns
    -------
    DelayMarginResult
        ``tau = inf`` if no crossing exists (delay-independent); ``tau = 0``
        with ``stable_at_zero = False`` if the system is unstable or marginal at ``tau = 0``.
    """
    A0m, A1m = _pair(A0, A1)
    dist = bool(distributed)
    method = check_method(method)
    at_zero = _at_zero(A0m, A1m, dist)
    if at_zero is not None:
        return at_zero
    parts = _parts(A0m, A1m, method)
    cands, note, (lo, hi), paths = _crossing_candidates(parts, dist, n_grid, omega_min, omega_max, method)
    if not cands:
        return DelayMarginResult(
            math.inf, math.nan, True, True, (), None, None, "frequency-sweep", dist,
            f"no imaginary-axis crossing for w in [{lo:.3g}, {hi:.3g}] rad/s: stable for every tau >= 0" + note,
            paths=paths,
        )
    tau_s, w_s = cands[0]
    how, method = method, "frequency-sweep"
    vb = va = None
    if verify:
        vb = _alpha(A0m, A1m, tau_s * (1 - 2e-3), dist, how) < 0
        if not vb:
            tau_s, w_s, method = _scan_margin(A0m, A1m, dist, tau_s, w_s, method, how)
            vb = _alpha(A0m, A1m, tau_s * (1 - 2e-3), dist, how) < 0
        va = _alpha(A0m, A1m, tau_s * (1 + 2e-3), dist, how) > 0
    msg = (f"first crossing at tau = {tau_s:.6g} s, w = {w_s:.6g} rad/s"
           + ("" if va is None or va else " (the root touches the axis and returns: no change of stability there)")
           + note)
    return DelayMarginResult(
        float(tau_s), float(w_s), True, False, tuple(cands), vb, va, method, dist, msg, paths=paths,
    )


def _crossing_candidates(
    parts: list[_Part], dist: bool, n_grid: int, omega_min: float | None, omega_max: float | None,
    method: str = "auto",
) -> tuple[list[tuple[float, float]], str, tuple[float, float], tuple[str, ...]]:
    """Every crossing ``(tau, omega)`` of the factors of ``det Delta`` (and, distributed, through
    ``s = 0``), sorted, the smallest ones polished on the factor they belong to; the note on
    unresolved (marginal) brackets; the frequency range searched; how each factor was searched.

    A commuting pair (retarded) has its crossings in closed form (:mod:`uavgames.delay._scalar`),
    exact; any other factor is swept on its own log grid of ``n_grid`` frequencies.
    """
    cands: list[tuple[float, float, int]] = []  # (tau, omega, part index; -1: exact)
    marginal: list[float] = []
    paths: list[str] = []
    los, his = [], []
    for k, p in enumerate(parts):
        if p.kind == "pair" and not dist:
            paths.append("closed-form")
            # the default range of a sweep of this factor: below 1e-6 of its bound a crossing is
            # not resolved above rounding (e.g. mu = lam real, where |mu|^2 - lam^2 is rounding)
            w_lo = 1e-6 * _PairRange(p).omega_hi() if omega_min is None else omega_min
            for t, w in pair_crossings(p.lam, p.mu):
                if w >= w_lo and (omega_max is None or w <= omega_max):
                    cands.append((t, w, -1))
            continue
        paths.append("sweep")
        sw = _Sweep(p.A0, p.A1, dist)
        lo, hi = _omega_range([sw], omega_min, omega_max)
        los.append(lo)
        his.append(hi)
        found, marg = _unit_crossings(sw, _grid(lo, hi, n_grid), batched=method != "general")
        marginal.extend(marg)
        for w, mu in found:
            th = float(np.angle(mu)) % (2 * np.pi)
            cands.append((th / w, w, k))
        if dist:
            # real roots through s = 0: det(A0 + tau A1) = 0, tau > 0
            with np.errstate(all="ignore"):
                gev = sla.eigvals(p.A0, -p.A1)
            for t in gev:
                if np.isfinite(t) and abs(t.imag) <= 1e-9 * (1 + abs(t)) and t.real > 0:
                    cands.append((float(t.real), 0.0, -1))
    note = ""
    if marginal:
        note = (f"; {len(marginal)} unresolved near-unit-modulus bracket(s) at w <= {max(marginal):.3g} rad/s "
                f"(|mu| within {MARGINAL_MODULUS:g} of 1, rounding level: a boundary case) were not counted")
    if not los:
        lo, hi = _omega_range([_PairRange(p) for p in parts], omega_min, omega_max)
        los, his = [lo], [hi]
    rng = (min(los), max(his))
    seen: dict[tuple[float, float], int] = {}
    for t, w, k in cands:
        seen.setdefault((t, w), k)
    srt = sorted(seen)
    out: list[tuple[float, float]] = []
    if srt:
        # polish the candidates that can be the smallest (the rest are only estimates, to ~1e-4)
        near = [c for c in srt if c[0] <= 1.02 * srt[0][0]][:8]
        for t, w in near:
            k = seen[(t, w)]
            out.append((t, w) if k < 0 else _polish_crossing(parts[k].A0, parts[k].A1, dist, t, w))
        out = sorted(out + srt[len(near):])
    return out, note, rng, tuple(paths)


class _PairRange:
    """The default frequency range of a pair factor (for the message when nothing was swept)."""

    def __init__(self, p: _Part) -> None:
        self.w = 1.05 * (float(np.max(np.abs(p.lam), initial=0.0)) + float(np.max(np.abs(p.mu), initial=0.0)))

    def omega_hi(self) -> float:
        return self.w + 1e-12


def _scan_margin(
    A0m: FloatArray, A1m: FloatArray, dist: bool, tau_s: float, w_s: float, method: str, how: str = "auto"
) -> tuple[float, float, str]:
    """A crossing was missed: scan the rightmost root on ``[0, tau_s]`` and bisect.

    Returns ``(tau, omega, 'scan')``, or the inputs when the scan finds no unstable delay.
    """
    ts = np.linspace(0.0, tau_s, 41)[1:]
    prev = 0.0
    for t in ts:
        if _alpha(A0m, A1m, float(t), dist, how) >= 0:
            a, b = prev, float(t)
            for _ in range(40):
                m = 0.5 * (a + b)
                if _alpha(A0m, A1m, m, dist, how) >= 0:
                    b = m
                else:
                    a = m
            tau_s, w_s, method = b, math.nan, "scan"
            r = characteristic_roots(A0m, A1m, b, dist, count=2, method=how).roots
            w_s = float(abs(r[0].imag))
            break
        prev = float(t)
    return tau_s, w_s, method
