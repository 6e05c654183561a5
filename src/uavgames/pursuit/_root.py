"""Compiled (numba) scalar HJI root of :mod:`uavgames.pursuit.value`: ``G(p) = c`` per element.

``G(p) = 2 r_p lam_p log cosh(p / (2 r_p)) - 2 r_e lam_e log cosh(p / (2 r_e))`` is increasing for ``p > 0``.
The algorithm is the safeguarded Newton iteration documented at :func:`uavgames.pursuit.value._newton_root`
(its start, bracket, steps and stopping rules), run element by element: the simulators call the gradient at
every RK4 stage on a handful of games, where numpy's per-call overhead (about 200 small-array operations per
root) cost 0.5-1 ms per call and this loop costs microseconds.  Element by element, a batch gives each game
the same root as a call for that game alone.

numba cannot be mutated by mutmut: these functions are checked against ``brentq`` and the closed forms in
tests/pursuit/test_value_newton_*.py.
"""

from __future__ import annotations

import math

import numba

__all__ = ["log_cosh1", "newton_start", "newton_starts", "newton_roots"]

_LOG2 = math.log(2.0)
_TOL = 4.0 * 2.220446049250313e-16  # 4 eps (float64)


@numba.njit(cache=True, fastmath=False)
def log_cosh1(x):
    """``uavgames.pursuit.game.log_cosh`` of one float: ``log1p(2 sinh(x/2)^2)``, ``|x| - log 2`` from 700."""
    x = abs(x)
    if x < 700.0:
        s = math.sinh(0.5 * x)
        return math.log1p(2.0 * s * s)
    return x - _LOG2


@numba.njit(cache=True, fastmath=False)
def _g_minus_c(x, wp, we, ap, ae, c):
    return wp * log_cosh1(ap * x) - we * log_cosh1(ae * x) - c


@numba.njit(cache=True, fastmath=False)
def newton_start(c, lam_p, lam_e, rp, re):
    """The start of one root: whichever of the small- and large-``p`` asymptotes' roots has the smaller
    ``|G - c|`` (ties: the small one)."""
    ap, ae = 0.5 / rp, 0.5 / re
    wp, we = 2.0 * rp * lam_p, 2.0 * re * lam_e
    c2 = (lam_p / rp - lam_e / re) / 4.0
    beta = -_LOG2 * (wp - we)
    small = math.sqrt(c / c2)
    large = max((c - beta) / (lam_p - lam_e), 0.0)
    if abs(_g_minus_c(small, wp, we, ap, ae, c)) <= abs(_g_minus_c(large, wp, we, ap, ae, c)):
        return small
    return large


@numba.njit(cache=True, fastmath=False)
def newton_starts(c, lam_p, lam_e, rp, re, out):
    """:func:`newton_start` of each element of the 1-D arrays ``c, rp, re`` into ``out``."""
    for i in range(c.size):
        out[i] = newton_start(c[i], lam_p, lam_e, rp[i], re[i])


@numba.njit(cache=True, fastmath=False)
def newton_roots(c, lam_p, lam_e, rp, re, p0, max_newton, out):
    """``out[i]``: the root of ``G(p) = c[i] > 0`` with weights ``rp[i], re[i]`` (1-D arrays), from
    :func:`newton_start` or, where ``p0[i] > 0``, from ``p0[i]``.  Returns the number of elements that did not
    converge in ``max_newton`` steps (their ``out`` is the last iterate)."""
    failed = 0
    for i in range(c.size):
        ci, rpi, rei = c[i], rp[i], re[i]
        ap, ae = 0.5 / rpi, 0.5 / rei
        wp, we = 2.0 * rpi * lam_p, 2.0 * rei * lam_e
        p = p0[i] if p0[i] > 0.0 else newton_start(ci, lam_p, lam_e, rpi, rei)
        lo, hi = 0.0, p
        for _ in range(2100):  # bracket: G(hi) >= c
            if not _g_minus_c(hi, wp, we, ap, ae, ci) < 0.0:
                break
            lo, hi = hi, 2.0 * hi
        p = min(max(p, lo), hi)
        done = False
        for _ in range(max_newton):
            term_p = wp * log_cosh1(ap * p)
            f = term_p - we * log_cosh1(ae * p) - ci
            if f < 0.0:
                lo = p
            if f > 0.0:
                hi = p
            slope = lam_p * math.tanh(ap * p) - lam_e * math.tanh(ae * p)
            new = p - f / slope if slope != 0.0 else math.nan  # (numpy: +-inf or nan; all bisect below)
            if not math.isfinite(new) or new < lo or new > hi:
                new = 0.5 * (lo + hi)
            # 16 eps, not 4: G = term_p - term_e cancels, so f carries rounding noise of a few eps of the terms
            if abs(f) <= 4.0 * _TOL * (ci + term_p) or abs(new - p) <= _TOL * new or hi - lo <= _TOL * hi:
                done = True
                break
            p = new
        out[i] = p
        if not done:
            failed += 1
    return failed
