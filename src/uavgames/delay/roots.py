"""Characteristic function and rightmost characteristic roots of linear delay systems.

* :func:`characteristic_matrix` - ``Delta(s)``: ``s I - A0 - A1 e^{-s tau}``
  (retarded) or ``s I - A0 - A1 (1 - e^{-s tau}) / s`` (distributed).
* :func:`rightmost_roots` / :func:`characteristic_roots` - exact roots: a
  Chebyshev collocation of the infinitesimal generator (Breda, Maset and
  Vermiglio, SIAM J. Sci. Comput. 27, 2005), Newton refinement on
  ``det Delta``, multiplicities by the argument principle.

Chebyshev collocation helpers (private):

* :func:`cheb` - Chebyshev extremal nodes ``x_k = cos(k pi / M)`` on [-1, 1]
  and the first-derivative collocation matrix (Trefethen, *Spectral Methods
  in MATLAB*, ``cheb.m``).
* :func:`clencurt` - Clenshaw-Curtis quadrature weights on the same nodes
  (Trefethen, ``clencurt.m``); they integrate polynomials of degree ``M``
  exactly, in particular constants (sum of weights = 2).
* :func:`phi1`, :func:`dphi1` - ``g(z) = (1 - e^{-z}) / z`` and ``g'(z)``, the
  kernel of the distributed-delay characteristic function
  ``lambda I - A0 - A1 (1 - e^{-lambda tau}) / lambda = lambda I - A0 - tau g(lambda tau) A1``.
  Both are entire functions; near ``z = 0`` they are evaluated from their
  Taylor series (``g(0) = 1``, ``g'(0) = -1/2``), so the removable
  singularity of ``(1 - e^{-lambda tau}) / lambda`` at ``lambda = 0`` never
  divides by zero.

Roots are sorted by real part, descending (ties: larger imaginary part
first) and repeated according to multiplicity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import linear_sum_assignment

from uavgames.delay._common import (
    _EPS,
    ComplexArray,
    FloatArray,
    _pair,
    _sorted_desc,
    lowest_in_component,
    validate_tau,
)
from uavgames.delay._cheb import clencurt, cheb, dphi1, phi1  # noqa: F401 (cheb, clencurt: re-exported)
from uavgames.delay._scalar import pair_roots
from uavgames.delay._structure import _parts, check_method
from uavgames.errors import ConvergenceError, ParameterError

__all__ = [
    "characteristic_matrix",
    "characteristic_roots",
    "rightmost_roots",
    "RootsResult",
    "MAX_COLLOCATION_SIZE",
]

#: Relative residual sigma_min(Delta(s)) / scale below which a refined candidate is accepted as a root.
_ACCEPT_RESIDUAL = 1e-9
#: Largest collocation matrix (rows) that characteristic_roots builds per block.
MAX_COLLOCATION_SIZE = 4000


# =============================================================================
# characteristic function and roots
# =============================================================================
def characteristic_matrix(
    A0: ArrayLike, A1: ArrayLike, tau: float, s: complex, distributed: bool = False
) -> ComplexArray:
    """``Delta(s)``: ``s I - A0 - A1 e^{-s tau}``, or if distributed ``s I - A0 - A1 (1 - e^{-s tau}) / s``
    (value ``-A0 - tau A1`` at ``s = 0``)."""
    A0m, A1m = _pair(A0, A1)
    tau = validate_tau(tau)
    return _Char(A0m, A1m, tau, distributed).delta(complex(s))[0]


class _Char:
    """``Delta(s)``, ``Delta'(s)`` and a scale for relative residuals."""

    def __init__(self, A0: FloatArray, A1: FloatArray, tau: float, distributed: bool) -> None:
        self.A0 = A0.astype(complex)
        self.A1 = A1.astype(complex)
        self.I = np.eye(A0.shape[0], dtype=complex)
        self.tau = tau
        self.distributed = distributed
        self.n0 = float(np.linalg.norm(A0, 2))
        self.n1 = float(np.linalg.norm(A1, 2))

    def coef(self, s: complex) -> tuple[complex, complex]:
        """(c(s), c'(s)) with Delta = s I - A0 - c(s) A1."""
        t = self.tau
        with np.errstate(over="ignore", invalid="ignore"):
            if self.distributed:
                z = s * t
                return t * phi1(z), t * t * dphi1(z)
            e = complex(np.exp(-s * t))
            return e, -t * e

    def delta(self, s: complex) -> tuple[ComplexArray, ComplexArray, float]:
        c, dc = self.coef(s)
        D = s * self.I - self.A0 - c * self.A1
        Dp = self.I - dc * self.A1
        scale = abs(s) + self.n0 + abs(c) * self.n1 + 1e-300
        return D, Dp, scale

    def log_det_derivative(self, s: complex) -> complex:
        """``d/ds log det Delta(s) = tr(Delta^-1 Delta')`` (nan when singular / not finite)."""
        D, Dp, _ = self.delta(s)
        if not (np.all(np.isfinite(D)) and np.all(np.isfinite(Dp))):
            return complex(np.nan)
        try:
            X = np.linalg.solve(D, Dp)
        except np.linalg.LinAlgError:
            return complex(np.inf)
        return complex(np.trace(X))

    def rel_residual(self, s: complex) -> float:
        D, _, scale = self.delta(s)
        if not np.all(np.isfinite(D)):
            return math.inf
        return float(np.linalg.svd(D, compute_uv=False)[-1] / scale)


def _newton(ch: _Char, s0: complex, maxit: int = 100, mult: int = 1,
            max_drift: float = math.inf) -> tuple[complex, bool, float]:
    """Newton on det Delta: ``s <- s - m / tr(Delta^-1 Delta')``.

    Quadratic for simple roots (or the right multiplicity ``m``), linear with
    ratio ``(k-1)/k`` for a root of multiplicity ``k > m``; it stops at the
    rounding floor (steps stop decreasing), which for a defective root of
    multiplicity k is about ``eps^(1/k)`` - the root's own conditioning.
    Returns (best iterate, diverged, last accepted step size); ``diverged`` is
    also set when an iterate moves farther than ``max_drift`` from ``s0``.
    """
    s = complex(s0)
    real = s.imag == 0.0
    best_s, best_step = s, math.inf
    stalls = 0
    for _ in range(maxit):
        tr = ch.log_det_derivative(s)
        if tr == complex(np.inf):  # exactly singular: s is a root
            return s, False, 0.0
        if not np.isfinite(tr) or tr == 0:
            break
        step = mult / tr
        if real:
            step = complex(step.real, 0.0)
        if abs(step) > 10.0 * (1.0 + abs(s0)):
            return best_s, True, best_step
        s = s - step
        if abs(s - s0) > max_drift:
            return best_s, True, best_step
        a = abs(step)
        if a < best_step:
            best_step, best_s = a, s
            stalls = 0
        else:
            stalls += 1
            if stalls >= 4:
                break
        if a <= 4 * _EPS * (1.0 + abs(s)):
            return s, False, a
    return best_s, False, best_step


def _contour_moments(ch: _Char, c: complex, r: float, K: int = 64) -> tuple[float, complex, float]:
    """Zero count ``m``, centroid of the zeros of ``det Delta`` inside ``|s - c| = r``, and an error estimate.

    ``m = (1/2 pi j) \\oint tr(Delta^-1 Delta') ds`` and
    ``sum = (1/2 pi j) \\oint s tr(Delta^-1 Delta') ds`` by the trapezoid rule
    (exponentially accurate for these analytic periodic integrands; the error
    estimate is the change from K/2 to K points).  The integrand is evaluated
    at distance ``r`` from the zeros, so the centroid ``sum / m`` of a
    multiple (even defective) root is accurate where Newton stalls at
    ``eps^(1/m)``.  Returns ``(nan, nan, inf)`` when unreliable.
    """
    th = 2 * np.pi * np.arange(K) / K
    t0 = np.zeros(K, dtype=complex)
    t1 = np.zeros(K, dtype=complex)
    for k, t in enumerate(th):
        e = np.exp(1j * t)
        z = c + r * e
        tr = ch.log_det_derivative(z)
        if not np.isfinite(tr):
            return math.nan, complex(math.nan), math.inf
        t0[k] = tr * e
        t1[k] = tr * e * z
    m0 = t0.sum() * r / K
    if abs(m0.imag) > 0.25 or abs(m0.real - round(m0.real)) > 0.25 or round(m0.real) < 1:
        return math.nan, complex(math.nan), math.inf
    m = float(round(m0.real))
    m1 = t1.sum() * r / K
    m1_half = t1[::2].sum() * 2 * r / K
    return m, complex(m1 / m), float(abs(m1 - m1_half) / m)


def _generator(A0: FloatArray, A1: FloatArray, tau: float, M: int, distributed: bool) -> FloatArray:
    """Chebyshev collocation of the infinitesimal generator on [-tau, 0] (M + 1 nodes, theta_0 = 0).

    Rows of node 0 hold the right-hand side (``A0 phi(0) + A1 phi(-tau)``, or
    ``A0 phi(0) + A1 sum_k w_k phi(theta_k)`` with Clenshaw-Curtis weights);
    the other rows hold ``phi' = (2/tau) D phi``.
    """
    n = A0.shape[0]
    x, D = cheb(M)
    Dt = (2.0 / tau) * D
    G = np.zeros((n * (M + 1), n * (M + 1)))
    G[:n, :n] = A0
    if distributed:
        w = 0.5 * tau * clencurt(M)
        G[:n, :] += np.kron(w[None, :], A1)
    else:
        G[:n, n * M:] += A1
    G[n:, :] = np.kron(Dt[1:, :], np.eye(n))
    return G


def _refine(ch: _Char, cand: ComplexArray, count: int) -> tuple[list[complex], int]:
    """Newton-refine collocation eigenvalues (right to left) until ``count`` accepted roots
    are safely known; drop candidates that do not converge to a root nearby; fix
    multiplicities and clustered roots by contour integrals.

    Only the closed upper half plane is refined; the lower half is its mirror
    image (``A0``, ``A1`` are real), so the output is exactly
    conjugate-symmetric.  Returns (roots, number of candidates dropped).
    """
    acc, dropped = _newton_candidates(ch, cand, count)
    upper, d = _resolve_clusters(ch, [z for z, _ in acc])
    dropped += d
    out: list[complex] = []
    for z in upper:
        out.append(z)
        if z.imag != 0:
            out.append(z.conjugate())
    return out, dropped


def _newton_candidates(ch: _Char, cand: ComplexArray, count: int) -> tuple[list[tuple[complex, float]], int]:
    """Newton from the collocation eigenvalues with ``Im >= 0``, right to left, until ``count``
    roots are safely known.  Returns ((root with Im >= 0, last Newton step) list, number dropped)."""
    order = np.argsort(-cand.real, kind="stable")
    acc: list[tuple[complex, float]] = []  # (root with Im >= 0, last relative Newton step)
    n_found = 0  # roots represented by acc (a complex one stands for its pair)
    dropped = 0
    tried = 0
    max_tries = 6 * count + 40
    for i in order:
        c = complex(cand[i])
        if c.imag < -1e-9 * (1.0 + abs(c)):
            continue  # handled by its conjugate
        if n_found >= count:
            kth = sorted((z.real for z, _ in acc), reverse=True)[min(count, len(acc)) - 1]
            if c.real < kth - 0.05 * (1.0 + abs(kth)):
                break
        tried += 1
        if tried > max_tries:
            break
        start = complex(c.real, 0.0) if abs(c.imag) <= 1e-9 * (1.0 + abs(c)) else c
        drift = 0.1 * (1.0 + abs(c))
        z, diverged, step = _newton(ch, start, max_drift=drift)
        if diverged or abs(z - c) > drift or ch.rel_residual(z) > _ACCEPT_RESIDUAL:
            dropped += 1
            continue
        if z.imag < 0:
            z = z.conjugate()
        if z.imag <= 1e-12 * (1.0 + abs(z)):
            z = complex(z.real, 0.0)
        acc.append((z, step))
        n_found += 1 if z.imag == 0 else 2
    return acc, dropped


def _resolve_clusters(ch: _Char, zs: list[complex]) -> tuple[list[complex], int]:
    """Clusters of accepted roots (``Im >= 0``): a multiple root, or two candidates that found the
    same root, become one root repeated by the multiplicity counted by contour integrals; close but
    distinct simple roots stay.  A cluster at the real axis (its mirror image within the grouping
    distance) is counted on a circle centred on the axis, with the members' conjugates.  Returns
    (roots, number of candidates dropped)."""
    dropped = 0
    groups = _group_idx(zs, 1e-4)
    centers = [complex(np.mean([zs[k] for k in g])) for g in groups]
    upper: list[complex] = []
    for gi, g in enumerate(groups):
        members = [zs[k] for k in g]
        if len(g) == 1:
            upper.append(members[0])
            continue
        c = centers[gi]
        on_axis = 2 * abs(c.imag) <= 1e-4 * (1.0 + abs(c))
        full = members
        if on_axis:
            c = complex(c.real, 0.0)
            full = members + [z.conjugate() for z in members if z.imag != 0]
        n = len(full)
        spread = max(abs(z - c) for z in full)
        others = [abs(c - centers[j]) for j in range(len(groups)) if j != gi]
        others += [abs(c - centers[j].conjugate()) for j in range(len(groups))
                   if abs(c - centers[j].conjugate()) > 0 and not (on_axis and j == gi)]
        # the largest safe circle first: at distance r from a defective root of multiplicity k,
        # cond(Delta) ~ r^-k, so a wider circle gives a more accurate centroid
        rmax = 0.4 * min(others) if others else math.inf
        radii = [min(f * (1.0 + abs(c)), rmax) for f in (0.1, 0.03, 0.01)]
        radii = sorted({r for r in radii if r > 2 * spread}, reverse=True)
        m, centroid = math.nan, complex(math.nan)
        for r in radii:
            mr, cr, err = _contour_moments(ch, c, r)
            if mr == n and err <= 1e-10 * (1.0 + abs(c)):
                m, centroid = mr, cr
                break
        if not math.isfinite(m):
            r = min(max(10 * spread, 1e-3 * (1.0 + abs(c))), rmax)
            m, centroid, _ = _contour_moments(ch, c, r) if r > 0 else (math.nan, complex(math.nan), 0.0)
        if not math.isfinite(m):
            upper.extend(members)
            continue
        mi = int(m)
        # close but distinct simple roots? (each alone in a small circle of its own; a root that
        # several candidates found counts once)
        tol = 1e-7 * (1.0 + abs(c))
        distinct: list[complex] = []
        for z in full:
            if all(abs(z - u) > tol for u in distinct):
                distinct.append(z)
        if mi == len(distinct) > 1:
            sep = min(abs(a - b) for ia, a in enumerate(distinct) for b in distinct[ia + 1:])
            kept = [z for z in distinct if z in members]
            if all(_contour_moments(ch, z, 0.3 * sep)[0] == 1.0 for z in kept):
                dropped += len(members) - len(kept)
                upper.extend(kept)
                continue
        if mi < n:
            dropped += n - mi
        root = complex(centroid.real, 0.0) if on_axis else centroid
        if abs(root.imag) <= 1e-12 * (1.0 + abs(root)):
            root = complex(root.real, 0.0)
        upper.extend([root] * mi)
    return upper, dropped


def _group_idx(zs: list[complex], tol: float) -> list[list[int]]:
    """Single-linkage clusters (indices) of points closer than ``tol (1 + |z|)``, in order of their first
    member."""
    z = np.asarray(zs, dtype=complex)
    near = np.abs(z[:, None] - z[None, :]) <= tol * (1.0 + np.abs(z)[:, None])
    i, j = np.nonzero(np.triu(near, 1))
    groups: dict[int, list[int]] = {}
    for k, low in enumerate(lowest_in_component(len(z), i, j)):
        groups.setdefault(low, []).append(k)
    return list(groups.values())


def _match_err(a: ComplexArray, b: ComplexArray) -> float:
    if len(a) != len(b):
        return math.inf
    if len(a) == 0:
        return 0.0
    C = np.abs(a[:, None] - b[None, :]) / (1.0 + np.abs(a[:, None]))
    r, c = linear_sum_assignment(C)
    return float(C[r, c].max())


@dataclass(frozen=True)
class RootsResult:
    """Rightmost characteristic roots and how they were obtained.

    ``roots`` are sorted by real part, descending, repeated by multiplicity;
    ``nodes`` is the number of Chebyshev intervals M of the last level per
    collocated block (``(0,)`` when none was collocated); ``residuals`` are
    ``sigma_min(Delta(s)) / (|s| + ||A0|| + |c(s)| ||A1||)``, with ``method='auto'``
    of the decoupled factor of ``det Delta`` that holds the root; ``paths`` says,
    per factor, how its roots were found (``'closed-form'``: Lambert W;
    ``'collocation'``).
    """

    roots: ComplexArray
    nodes: tuple[int, ...]
    residuals: FloatArray
    converged: bool
    dropped: int
    tau: float
    distributed: bool
    paths: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return {
            "roots": [[float(z.real), float(z.imag)] for z in self.roots],
            "nodes": list(self.nodes),
            "max_residual": float(np.max(self.residuals)) if self.residuals.size else 0.0,
            "converged": self.converged,
            "tau": self.tau,
            "distributed": self.distributed,
        }


def _block_roots(
    A0: FloatArray, A1: FloatArray, tau: float, distributed: bool, count: int, max_nodes: int, rtol: float
) -> tuple[ComplexArray, int, bool, int]:
    n = A0.shape[0]
    ch = _Char(A0, A1, tau, distributed)
    s_norm = ch.n0 + ch.n1 * (tau if distributed else 1.0)
    cap = min(max_nodes, MAX_COLLOCATION_SIZE // n - 1)
    if cap < 4:
        raise ConvergenceError(
            f"a decoupled block of size {n} is too large for the collocation (needs n(M+1) <= "
            f"{MAX_COLLOCATION_SIZE} with M >= 4); raise uavgames.delay.roots.MAX_COLLOCATION_SIZE."
        )
    M = int(min(cap, max(10, math.ceil(4 + 0.1 * tau * s_norm))))
    prev: ComplexArray | None = None
    dropped = 0
    while True:
        cand = np.linalg.eigvals(_generator(A0, A1, tau, M, distributed))
        roots, dropped = _refine(ch, cand, count)
        top = _sorted_desc(roots)[:count]
        if prev is not None and _match_err(top, prev) <= rtol:
            return top, M, True, dropped
        if M >= cap:
            return top, M, False, dropped
        prev = top
        M = min(cap, int(math.ceil(1.5 * M)))


def characteristic_roots(
    A0: ArrayLike,
    A1: ArrayLike,
    tau: float,
    distributed: bool = False,
    count: int = 6,
    *,
    max_nodes: int = 120,
    rtol: float = 1e-7,
    method: str = "auto",
) -> RootsResult:
    """Rightmost characteristic roots with diagnostics; see :func:`rightmost_roots`."""
    A0m, A1m = _pair(A0, A1)
    tau = validate_tau(tau)
    method = check_method(method)
    if not isinstance(count, (int, np.integer)) or isinstance(count, bool) or count < 1:
        raise ParameterError(f"count must be a positive integer, got {count!r}")
    count = int(count)
    if tau == 0.0:
        A = A0m if distributed else A0m + A1m
        ev = _sorted_desc(np.linalg.eigvals(A))[:count]
        ch = _Char(A0m, A1m, 0.0, distributed)
        res = np.array([ch.rel_residual(z) for z in ev])
        return RootsResult(ev, (0,), res, True, 0, 0.0, bool(distributed))
    found: list[tuple[complex, int]] = []  # (root, index of its part)
    parts = _parts(A0m, A1m, method)
    nodes: list[int] = []
    paths: list[str] = []
    conv = True
    dropped = 0
    for k, p in enumerate(parts):
        top = None
        if p.kind == "pair" and not distributed:
            r = pair_roots(p.lam, p.mu, tau, count)
            top = None if r is None else _sorted_desc(r)[:count]
            if top is not None:
                paths.append("closed-form")
        if top is None:
            top, M, ok, d = _block_roots(p.A0, p.A1, tau, bool(distributed), count, max_nodes, rtol)
            nodes.append(M)
            paths.append("collocation")
            conv = conv and ok
            dropped += d
        found.extend((z, k) for z in list(top) * p.copies)
    z = np.array([f[0] for f in found], dtype=complex)
    order = np.lexsort((-z.imag, -np.round(z.real, 10)))[:count] if z.size else np.zeros(0, int)
    roots = z[order]
    if method == "general":
        ch = _Char(A0m, A1m, tau, bool(distributed))
        res = np.array([ch.rel_residual(r) for r in roots])
    else:  # the residual in the decoupled factor of det Delta that holds the root
        chars: dict[int, _Char] = {}
        res = np.zeros(len(order))
        for j, i in enumerate(order):
            k = found[i][1]
            if k not in chars:
                chars[k] = _Char(parts[k].A0, parts[k].A1, tau, bool(distributed))
            res[j] = chars[k].rel_residual(complex(z[i]))
    return RootsResult(roots, tuple(nodes) if nodes else (0,), res, bool(conv), dropped, tau, bool(distributed),
                       tuple(paths))


def rightmost_roots(
    A0: ArrayLike,
    A1: ArrayLike,
    tau: float,
    distributed: bool = False,
    count: int = 6,
    *,
    max_nodes: int = 120,
    rtol: float = 1e-7,
    method: str = "auto",
) -> ComplexArray:
    """Rightmost characteristic roots of a linear delay system.

    ``distributed=False``: ``x' = A0 x + A1 x(t - tau)``, roots of
    ``det(s I - A0 - A1 e^{-s tau}) = 0``;
    ``distributed=True``: ``x' = A0 x + A1 int_{-tau}^0 x(t + s) ds``, roots of
    ``det(s I - A0 - A1 (1 - e^{-s tau}) / s) = 0`` (no spurious root at 0:
    ``s = 0`` is a root only if ``det(A0 + tau A1) = 0``).

    Method: Chebyshev collocation of the infinitesimal generator on
    ``[-tau, 0]`` (Breda-Maset-Vermiglio), Newton refinement of the
    candidates on ``det Delta`` (``s <- s - 1 / tr(Delta^-1 Delta')``),
    candidates that do not converge to a nearby root are dropped, and
    multiplicities are counted by the argument principle.  The number of
    nodes starts at ``max(10, 4 + tau (||A0|| + ||A1||)/10)`` and grows by 1.5x
    until the refined rightmost roots agree to ``rtol`` between two levels.
    Decoupled diagonal blocks (e.g. the three axes of ``J^c``) are solved
    separately.  ``tau = 0`` gives ``eig(A0 + A1)`` (``eig(A0)`` if distributed).

    ``method='auto'`` (default) first uses the structure (:mod:`uavgames.delay._structure`):
    the strongly connected components of the pattern of ``A0 | A1`` (``det Delta`` is the
    product of theirs), and within each, a simultaneous real Schur triangularisation when
    ``Q^T A1 Q`` is block triangular (``A1`` commuting with ``A0``, e.g. the seed form
    ``A1 = beta A0``); each commuting 1 x 1 / 2 x 2 pair ``(lam, mu)`` then has the roots
    ``lam + W_k(mu tau e^{-lam tau}) / tau`` (Lambert W, retarded only); the remaining
    blocks are collocated as above.  ``method='general'`` is the reference path: only the
    decoupled (connected) blocks, all collocated.

    Parameters
    ----------
    A0, A1 : array_like, shape (n, n)
    tau : float
        Delay [s], ``>= 0``.
    distributed : bool, default False
    count : int, default 6
        How many roots to return (fewer if the system has fewer, e.g.
        ``tau = 0`` or a finite spectrum).

    Returns
    -------
    ndarray of complex, shape (<= count,)
        Sorted by real part, descending; repeated by multiplicity.

    Raises
    ------
    ShapeError, NotFiniteError
        Non-square, mismatched or non-finite matrices.
    DelayError
        ``tau`` negative, NaN or infinite.
    ConvergenceError
        The roots did not settle within ``max_nodes`` collocation intervals.
    """
    r = characteristic_roots(A0, A1, tau, distributed, count, max_nodes=max_nodes, rtol=rtol, method=method)
    if not r.converged:
        raise ConvergenceError(
            f"the rightmost roots did not settle with up to {max(r.nodes)} Chebyshev intervals; "
            "pass a larger max_nodes or a looser rtol (characteristic_roots returns the last estimate)."
        )
    return r.roots
