"""Theorem 3's frequency test for ``x' = A0 x + beta A1 x(t - tau)``, and the frequency sweeps.

* :func:`sup_rho` - ``sup_{w > 0} rho((j w I - A0)^-1 beta A1)`` and its
  verdict.  With ``A0`` Hurwitz and ``A0 + A1`` Hurwitz, the retarded system
  is stable for every ``tau >= 0`` **if and only if**
  ``rho((j w I - A0)^-1 A1) < 1`` for all ``w > 0`` (Chen & Latchman 1995,
  "Frequency sweeping tests for stability independent of delay").  For
  ``A1 = beta J`` the radius tends to ``|beta|`` as ``w -> 0`` because
  ``(-J)^-1 J = -I``.
* :func:`beta_max_delay_independent` - the largest ``|beta|`` the test certifies.

The sweep classes (``_Sweep``, ``_CommutingSweep``) and the frequency range
are shared with :mod:`uavgames.delay.margin`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike
from scipy.optimize import minimize_scalar

from uavgames.delay._common import (
    _EPS,
    ComplexArray,
    FloatArray,
    _as_real_scalar,
    _pair,
)
from uavgames.delay._scalar import pair_rho0, pair_sup
from uavgames.delay._structure import _abscissa, _parts, _sigma_min, check_method
from uavgames.delay.stability import _tol
from uavgames.errors import ParameterError, ShapeError
from uavgames.linalg.checks import as_square

__all__ = ["sup_rho", "SupRhoResult", "beta_max_delay_independent", "BetaMaxResult"]


# =============================================================================
# frequency sweeps
# =============================================================================
class _CommutingSweep:
    """``rho((j w I - J)^-1 beta J) = |beta| max_k |mu_k / (j w - mu_k)|`` by spectral mapping
    (``mu_k`` the eigenvalues of ``J``).  Exact for ``A1 = beta J``, and unlike the
    eigenvalues of the matrix ``(j w I - J)^-1 J`` it does not amplify the rounding of a
    defective ``J`` near ``w -> 0`` (where ``rho -> |beta|``)."""

    def __init__(self, J: FloatArray, beta: float) -> None:
        self.mu = np.linalg.eigvals(J)
        self.beta = abs(beta)
        self.norm0 = float(np.linalg.norm(J, 2))
        self.norm1 = self.beta * self.norm0
        self.r = self.mu.size if self.beta > 0 else 0

    def omega_hi(self) -> float:
        return 1.05 * (self.norm0 + self.norm1) + 1e-12

    def rho(self, w: float) -> float:
        if self.r == 0:
            return 0.0
        d = 1j * w - self.mu
        if np.any(d == 0):
            return math.inf
        return float(self.beta * np.max(np.abs(self.mu / d)))


class _Sweep:
    """Eigenvalues ``mu(w)`` whose unit modulus marks an imaginary-axis root ``s = j w``.

    retarded:     ``mu`` = eigenvalues of ``(j w I - A0)^-1 A1``;
    distributed:  ``mu`` = eigenvalues of ``(w^2 I + j w A0 + A1)^-1 A1``.

    In both cases ``s = j w`` is a root for the delay ``tau`` iff some ``mu``
    equals ``e^{j w tau}``, i.e. ``|mu| = 1`` and
    ``w tau = arg(mu) (mod 2 pi)``.  (Distributed: multiply
    ``Delta(j w) = j w I - A0 - A1 (1 - z)/(j w)``, ``z = e^{-j w tau}``, by
    ``-j w``: ``(w^2 I + j w A0 + A1) - z A1`` is singular.)  Only the nonzero
    eigenvalues matter, so ``A1 = B C`` (rank r) is factored and the r x r
    matrix ``C (.)^-1 B`` is used; the retarded case reuses one complex
    Schur form of ``A0``.
    """

    def __init__(self, A0: FloatArray, A1: FloatArray, distributed: bool) -> None:
        self.n = A0.shape[0]
        self.distributed = distributed
        self.norm0 = float(np.linalg.norm(A0, 2))
        self.norm1 = float(np.linalg.norm(A1, 2))
        U, s, Vh = np.linalg.svd(A1)
        r = int(np.sum(s > max(A1.shape) * _EPS * s[0])) if s.size and s[0] > 0 else 0
        self.r = r
        if r == 0:
            return
        B = U[:, :r] * s[:r]
        C = Vh[:r]
        if distributed:
            self.A0, self.A1, self.B, self.C = A0, A1, B, C
        else:
            T, Q = sla.schur(A0.astype(complex), output="complex")
            self.T = T
            self.QhB = Q.conj().T @ B
            self.CQ = C @ Q

    def omega_hi(self) -> float:
        """Above this frequency every ``|mu| < 1`` (so no crossing)."""
        if self.distributed:
            # ||N|| <= ||A1|| / (w^2 - w ||A0|| - ||A1||) < 1  iff  w^2 - w||A0|| - 2||A1|| > 0
            w = 0.5 * (self.norm0 + math.sqrt(self.norm0**2 + 8.0 * self.norm1))
        else:
            # ||M|| <= ||A1|| / (w - ||A0||) < 1  iff  w > ||A0|| + ||A1||
            w = self.norm0 + self.norm1
        return 1.05 * w + 1e-12

    def eig(self, w: float) -> ComplexArray:
        if self.r == 0:
            return np.zeros(0, dtype=complex)
        try:
            if self.distributed:
                Pm = (w * w) * np.eye(self.n) + 1j * w * self.A0 + self.A1
                K = self.C @ np.linalg.solve(Pm, self.B)
            else:
                Tw = 1j * w * np.eye(self.n) - self.T
                K = self.CQ @ sla.solve_triangular(Tw, self.QhB)
        except (np.linalg.LinAlgError, ValueError):
            return np.full(self.r, np.inf + 0j)
        if not np.all(np.isfinite(K)):
            return np.full(self.r, np.inf + 0j)
        return np.linalg.eigvals(K)

    def rho(self, w: float) -> float:
        mu = self.eig(w)
        return float(np.max(np.abs(mu))) if mu.size else 0.0

    def eig_many(self, ws: FloatArray) -> ComplexArray:
        """:meth:`eig` at every frequency of ``ws``, shape ``(len(ws), r)``: batched solves and
        eigenvalues (one LAPACK sweep instead of one Python-level call per frequency), in chunks
        of about ``_BATCH_ENTRIES`` matrix entries."""
        ws = np.asarray(ws, dtype=float)
        if self.r == 0:
            return np.zeros((ws.size, 0), dtype=complex)
        out = np.empty((ws.size, self.r), dtype=complex)
        step = max(1, _BATCH_ENTRIES // (self.n * self.n))
        eye = np.eye(self.n)
        for a in range(0, ws.size, step):
            w = ws[a:a + step, None, None]
            try:
                if self.distributed:
                    P = (w * w) * eye + 1j * w * self.A0 + self.A1
                    K = self.C @ np.linalg.solve(P, np.broadcast_to(self.B, (w.shape[0],) + self.B.shape))
                else:
                    Tw = 1j * w * eye - self.T
                    K = self.CQ @ np.linalg.solve(Tw, np.broadcast_to(self.QhB, (w.shape[0],) + self.QhB.shape))
                bad = ~np.all(np.isfinite(K), axis=(1, 2))
                K[bad] = 0.0
                ev = np.linalg.eigvals(K)
                ev[bad] = np.inf
                out[a:a + step] = ev
            except np.linalg.LinAlgError:  # a singular frequency in the chunk: one by one
                out[a:a + step] = np.array([self.eig(float(x)) for x in ws[a:a + step]])
        return out

    def rho_many(self, ws: FloatArray) -> FloatArray:
        ev = self.eig_many(ws)
        return np.max(np.abs(ev), axis=1) if ev.shape[1] else np.zeros(len(ws))


class _PairSweep:
    """``rho(w) = max_i |mu_i| / |j w - lam_i|`` of a commuting pair factor, with its sup in closed form."""

    def __init__(self, lam: ComplexArray, mu: ComplexArray) -> None:
        self.lam, self.mu = lam, mu
        self.r = int(np.count_nonzero(mu))

    def omega_hi(self) -> float:
        return 1.05 * (float(np.max(np.abs(self.lam))) + float(np.max(np.abs(self.mu)))) + 1e-12

    def rho(self, w: float) -> float:
        d = np.abs(1j * w - self.lam)
        with np.errstate(divide="ignore", invalid="ignore"):
            v = np.where(self.mu == 0, 0.0, np.abs(self.mu) / d)
        return float(np.max(v))

    def sup(self, lo: float, hi: float) -> tuple[float, float]:
        return pair_sup(self.lam, self.mu, lo, hi)


#: Entries (frequencies x n x n) per batched evaluation of a sweep.
_BATCH_ENTRIES = 1 << 21


def _grid(w_lo: float, w_hi: float, n_grid: int) -> FloatArray:
    return np.geomspace(w_lo, w_hi, n_grid)


def _sup_over_omega(sw: _Sweep | _CommutingSweep, w_lo: float, w_hi: float, n_grid: int,
                    batched: bool = True) -> tuple[float, float]:
    """max over w in [w_lo, w_hi] of rho(w): log grid (batched unless for the reference path) +
    bounded Brent around the best local maxima."""
    ws = _grid(w_lo, w_hi, n_grid)
    vals = sw.rho_many(ws) if batched and hasattr(sw, "rho_many") else np.array([sw.rho(w) for w in ws])
    if not np.all(np.isfinite(vals)):
        i = int(np.flatnonzero(~np.isfinite(vals))[0])
        return math.inf, float(ws[i])
    best_val, best_w = float(vals.max()), float(ws[int(vals.argmax())])
    # interior local maxima, best first (top 4)
    peaks = [i for i in range(1, len(ws) - 1) if vals[i] >= vals[i - 1] and vals[i] >= vals[i + 1]]
    peaks = sorted(peaks, key=lambda i: -vals[i])[:4]
    for i in peaks:
        lo, hi = math.log(ws[i - 1]), math.log(ws[i + 1])
        res = minimize_scalar(lambda u: -sw.rho(math.exp(u)), bounds=(lo, hi), method="bounded",
                              options={"xatol": 1e-10})
        v = -float(res.fun)
        if v > best_val:
            best_val, best_w = v, math.exp(float(res.x))
    return best_val, best_w


def _rho_at_zero(A0: FloatArray, A1: FloatArray) -> float:
    """``lim_{w -> 0} rho((j w I - A0)^-1 A1) = rho(A0^-1 A1)`` (inf when A0 is singular)."""
    try:
        X = np.linalg.solve(A0, A1)
    except np.linalg.LinAlgError:
        return math.inf
    if not np.all(np.isfinite(X)):
        return math.inf
    return float(np.max(np.abs(np.linalg.eigvals(X))))


@dataclass(frozen=True)
class SupRhoResult:
    """Theorem 3's frequency test for ``x' = A0 x + beta A1 x(t - tau)`` (seed form: ``A0 = A1 = J``).

    Attributes
    ----------
    sup_rho : float
        ``sup_{w > 0} rho((j w I - A0)^-1 beta A1)`` including the ``w -> 0`` limit.
    omega_peak : float
        Where the sup is reached [rad/s]; ``0.0`` when it is only the ``w -> 0`` limit.
    limit_at_zero : float
        ``rho(A0^-1 beta A1)`` (= ``|beta|`` for ``A1 = J``).
    max_positive_omega : float
        Largest radius found at a frequency ``w > 0`` (grid and refinement).
    a0_hurwitz, sum_hurwitz : bool
        ``A0`` Hurwitz; ``A0 + beta A1`` Hurwitz (stability at ``tau = 0``).  Both with the axis
        tolerance of :func:`~uavgames.delay.axis_tolerance`: spectral abscissa ``< -tol`` and
        (for the sum) not singular to within ``tol``; so ``A0 + beta A1 = 0`` (the seed form
        with ``beta = -1``, where ``s = 0`` is a root for every delay) is never certified.
    sum_marginal : bool
        ``A0 + beta A1`` has an eigenvalue within ``tol`` of the imaginary axis or is singular
        to within ``tol``: the system is marginal at ``tau = 0``, not unstable.
    delay_independent : bool
        The test certifies stability for every ``tau >= 0``: both Hurwitz and
        ``rho < 1`` at every ``w > 0`` checked.  With ``A0`` Hurwitz the test
        is necessary and sufficient, so ``False`` (with both Hurwitz) means a
        finite delay margin exists.
    boundary : bool
        ``sup_rho`` is within 1e-6 of 1 (a marginal certificate, e.g. ``beta = 1``
        with a ``J`` whose eigenvalues are all real: ``rho -> 1`` only as ``w -> 0``).
    verdict : str
    """

    beta: float
    sup_rho: float
    omega_peak: float
    limit_at_zero: float
    max_positive_omega: float
    omega_searched: tuple[float, float]
    a0_hurwitz: bool
    sum_hurwitz: bool
    delay_independent: bool
    boundary: bool
    verdict: str
    sum_marginal: bool = False

    def to_dict(self) -> dict[str, Any]:
        return {
            "beta": self.beta,
            "sup_rho": self.sup_rho,
            "omega_peak": self.omega_peak,
            "limit_at_zero": self.limit_at_zero,
            "max_positive_omega": self.max_positive_omega,
            "omega_searched": list(self.omega_searched),
            "a0_hurwitz": self.a0_hurwitz,
            "sum_hurwitz": self.sum_hurwitz,
            "delay_independent": self.delay_independent,
            "boundary": self.boundary,
            "verdict": self.verdict,
            "sum_marginal": self.sum_marginal,
        }


def _omega_range(sweeps: list, w_lo: float | None, w_hi: float | None) -> tuple[float, float]:
    hi = max([s.omega_hi() for s in sweeps] + [1e-12]) if w_hi is None else float(w_hi)
    lo = 1e-6 * hi if w_lo is None else float(w_lo)
    if not (0 < lo < hi) or not math.isfinite(hi):
        raise ParameterError(f"need 0 < omega_min < omega_max, got {lo}, {hi}")
    return lo, hi


def sup_rho(
    J: ArrayLike,
    beta: float = 1.0,
    *,
    A1: ArrayLike | None = None,
    n_grid: int = 400,
    omega_min: float | None = None,
    omega_max: float | None = None,
    method: str = "auto",
) -> SupRhoResult:
    """Theorem 3's test: ``sup_{w > 0} rho((j w I - J)^-1 beta J)`` and its verdict.

    Parameters
    ----------
    J : array_like, shape (n, n)
        ``A0`` (the seed's ``J^c``).
    beta : float, default 1.0
        Gain of the delayed term.
    A1 : array_like, shape (n, n), optional
        Delayed-state matrix before the gain; default ``J`` (seed form 2.48).
        Pass the ``A1`` of :func:`uavgames.formation.matrices.physical_delay_matrices`
        for the link model.
        When omitted, ``rho`` is evaluated by spectral mapping,
        ``|beta| max_k |mu_k / (j w - mu_k)|`` over the eigenvalues ``mu_k``
        of ``J`` (exact, since ``A1 = beta J`` commutes with ``J``); otherwise
        from the eigenvalues of ``C (j w I - A0)^-1 B`` with ``beta A1 = B C``.
    n_grid : int, default 400
        Log-spaced frequencies on ``[omega_min, omega_max]``; the best local
        maxima are refined by bounded scalar optimisation.
    omega_min, omega_max : float, optional
        Default ``omega_max = 1.05 (||A0|| + ||beta A1||)`` (beyond it
        ``rho < 1`` is guaranteed) and ``omega_min = 1e-6 omega_max``.  Below
        ``omega_min`` the ``w -> 0`` limit ``rho(A0^-1 beta A1)`` is used.
        With ``method='auto'`` the norms are those of the factors of
        :mod:`uavgames.delay._structure` (1.05 (|lam| + |mu|) for a commuting pair).
    method : {'auto', 'general'}, default 'auto'
        ``'auto'``: the radius of a block-triangular ``(j w I - A0)^-1 A1`` is the largest of its
        diagonal blocks', so the strongly connected components and the commuting eigenvalue
        pairs of :mod:`uavgames.delay._structure` are treated one by one, a pair in closed form
        (``sup_w |mu| / |j w - lam|`` at ``w = Im lam``); ``'general'``: the connected blocks,
        each swept (the reference path).

    Returns
    -------
    SupRhoResult
    """
    A0 = as_square("J", J)
    if A0.shape[0] == 0:
        raise ShapeError("J is empty; pass an n x n matrix with n >= 1.")
    beta = _as_real_scalar("beta", beta)
    base = A0 if A1 is None else _pair(A0, A1)[1]
    if n_grid < 8:
        raise ParameterError("n_grid must be at least 8")
    A1b = beta * base
    method = check_method(method)
    parts = _parts(A0, A1b, method)
    sweeps: list = []
    for p in parts:
        if p.kind == "pair":
            sweeps.append(_PairSweep(p.lam, p.mu))
        elif A1 is None:
            sweeps.append(_CommutingSweep(p.A0, beta))
        else:
            sweeps.append(_Sweep(p.A0, p.A1, distributed=False))
    lo, hi = _omega_range(sweeps, omega_min, omega_max)
    pos_max, w_peak = 0.0, 0.0
    for sw in sweeps:
        v, w = sw.sup(lo, hi) if isinstance(sw, _PairSweep) else _sup_over_omega(sw, lo, hi, n_grid,
                                                                                   method != "general")
        if v > pos_max:
            pos_max, w_peak = v, w
    if A1 is None:
        lim0 = abs(beta)  # (-J)^-1 beta J = -beta I
    else:  # rho(A0^-1 A1) is the largest over the factors (block triangular)
        lim0 = max(pair_rho0(p.lam, p.mu) if p.kind == "pair" else _rho_at_zero(p.A0, p.A1) for p in parts)
    a0_h = _abscissa(A0) < -_tol(A0, None, 0.0, False)
    tol_sum = _tol(A0, A1b, 0.0, False)
    a_sum = _abscissa(A0 + A1b)
    sing_sum = bool(_sigma_min(A0 + A1b) <= tol_sum)
    sum_h = a_sum < -tol_sum and not sing_sum
    sum_marg = not sum_h and a_sum <= tol_sum
    if lim0 >= pos_max:
        sup, w_sup = lim0, 0.0
    else:
        sup, w_sup = pos_max, w_peak
    certified = bool(a0_h and sum_h and pos_max < 1.0 and lim0 <= 1.0)
    boundary = bool(abs(sup - 1.0) <= 1e-6)
    verdict = _sup_verdict(bool(a0_h), bool(sum_h), certified, boundary, sup, pos_max, w_peak, sum_marg)
    return SupRhoResult(
        beta=beta, sup_rho=float(sup), omega_peak=float(w_sup), limit_at_zero=float(lim0),
        max_positive_omega=float(pos_max), omega_searched=(lo, hi), a0_hurwitz=bool(a0_h),
        sum_hurwitz=bool(sum_h), delay_independent=certified, boundary=boundary, verdict=verdict,
        sum_marginal=bool(sum_marg),
    )


def _sup_verdict(a0_h: bool, sum_h: bool, certified: bool, boundary: bool, sup: float, pos_max: float,
                 w_peak: float, sum_marginal: bool = False) -> str:
    """The sentence of :attr:`SupRhoResult.verdict`."""
    if not a0_h:
        return "not certified: A0 is not Hurwitz (necessary for stability independent of delay)"
    if sum_marginal:
        return ("not certified: A0 + beta A1 has an eigenvalue on the imaginary axis (within the axis tolerance) "
                "or is singular, so the system is only marginal at tau = 0 (if singular, s = 0 is a root for "
                "every delay)")
    if not sum_h:
        return "not certified: A0 + beta A1 is not Hurwitz, so the system is unstable already at tau = 0"
    if certified:
        tail = (" (boundary: rho -> 1 only in the limit w -> 0)" if boundary else "")
        return (f"certified: rho < 1 for all w > 0 checked (sup {sup:.6g}{tail}) and A0, A0 + beta A1 Hurwitz: "
                "stable for every tau >= 0")
    return (f"not certified: rho = {pos_max:.6g} >= 1 at w = {w_peak:.6g} rad/s; since rho -> 0 as w -> inf, "
            "some eigenvalue has modulus 1 at a finite w, so a root reaches the imaginary axis at a finite "
            "delay (NOT stable independent of delay; see delay_margin)")


@dataclass(frozen=True)
class BetaMaxResult:
    """Largest ``|beta|`` certified by Theorem 3's test.

    Every ``|beta| < beta_max`` is certified (then ``A0 + beta A1`` is
    Hurwitz automatically); ``beta = +beta_max`` / ``-beta_max`` only when the
    corresponding flag is set.  ``rho_star`` is the sup for ``beta = 1``.
    """

    beta_max: float
    rho_star: float
    omega_peak: float
    plus_boundary_certified: bool
    minus_boundary_certified: bool
    interval: str

    def to_dict(self) -> dict[str, Any]:
        return {
            "beta_max": None if math.isinf(self.beta_max) else self.beta_max,
            "rho_star": self.rho_star,
            "omega_peak": self.omega_peak,
            "plus_boundary_certified": self.plus_boundary_certified,
            "minus_boundary_certified": self.minus_boundary_certified,
            "interval": self.interval,
        }


def beta_max_delay_independent(
    J: ArrayLike, *, A1: ArrayLike | None = None, n_grid: int = 400
) -> BetaMaxResult:
    """Largest ``|beta|`` for which Theorem 3's test certifies ``x' = J x + beta A1 x(t - tau)``.

    ``beta_max = 1 / sup_{w>0} rho((j w I - J)^-1 A1)`` (``A1`` defaults to
    ``J``; ``rho`` is linear in ``|beta|``), combined with the requirement
    that ``J (1 + beta)`` (generally ``J + beta A1``) is Hurwitz.  For
    ``A1 = J`` the ``w -> 0`` limit is 1, so ``beta_max <= 1``, with equality
    iff ``rho < 1`` at every ``w > 0`` (e.g. all eigenvalues of ``J`` real);
    for an eigenvalue ``a + j b`` of ``J``, ``sup_w |mu / (j w - mu)| = |mu| / |a|``,
    so ``beta_max = min |Re mu| / |mu|`` (the smallest damping ratio).

    Returns
    -------
    BetaMaxResult
    """
    A0 = as_square("J", J)
    base = None if A1 is None else _pair(A0, A1)[1]
    if _abscissa(A0) >= -_tol(A0, None, 0.0, False):
        return BetaMaxResult(0.0, math.inf, 0.0, False, False, "none (J is not Hurwitz)")
    r = sup_rho(A0, 1.0, A1=base, n_grid=n_grid)
    rho_star = r.sup_rho
    if rho_star <= 0:
        return BetaMaxResult(math.inf, 0.0, 0.0, True, True, "all real beta (rho = 0)")
    bmax = 1.0 / rho_star
    attained = r.max_positive_omega >= r.limit_at_zero  # sup reached at some w > 0
    flags = []
    for sgn in (1.0, -1.0):
        if attained:
            flags.append(False)
            continue
        rr = sup_rho(A0, sgn * bmax, A1=base, n_grid=n_grid)
        flags.append(bool(rr.delay_independent))
    plus, minus = flags
    interval = f"{'[' if minus else '('}{-bmax:.6g}, {bmax:.6g}{']' if plus else ')'}"
    return BetaMaxResult(float(bmax), float(rho_star), float(r.omega_peak), plus, minus, interval)

