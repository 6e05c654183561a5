"""pursuit.value's HJI root ``G(p) = c``: its start against the asymptotes of ``G`` (each checked
against ``G`` itself here), and the bracket/bisection safeguard from starts far from the root,
against ``brentq`` (issue 13: the start and the safeguard of ``_newton_root`` had surviving mutants;
from its own start the Newton never leaves the bracket, so only a forced start reaches the safeguard).

G(p) = wp log cosh(p / (2 rp)) - we log cosh(p / (2 re)), wp = 2 rp lam_p, we = 2 re lam_e.
log cosh x = x^2 / 2 + O(x^4) gives G ~ c2 p^2, c2 = (lam_p / rp - lam_e / re) / 4;
log cosh x = |x| - log 2 + O(e^{-2|x|}) gives G ~ (lam_p - lam_e) p + beta, beta = -log 2 (wp - we).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from uavgames.pursuit import value as value_module
from uavgames.pursuit.value import hji_scalar

EPS = np.finfo(float).eps
# lam_p > lam_e, lam_p / r_p > lam_e / r_e; beta = -log 2 (wp - we) < 0 in the first four, > 0 in the last
# two (we > wp); the last has small weights, so the large-p asymptote holds already at p ~ 0.5
GAMES = [(2.0, 1.0, 1.0, 0.6), (3.0, 1.0, 0.5, 0.3), (10.0, 1.0, 1.0, 0.11), (1.5, 1.0, 1.0, 1.3),
         (2.0, 1.9, 0.3, 3.0), (2.0, 1.9, 0.01, 0.05)]
C = np.array([1e-12, 1e-6, 1e-3, 0.05, 0.5, 2.0, 10.0, 1e3, 1e7])


def _asymptotes(lp, le, rp, re):
    c2 = (lp / rp - le / re) / 4.0
    beta = -np.log(2.0) * (2 * rp * lp - 2 * re * le)
    return c2, beta


def _root(c, lp, le, rp, re):
    hi = 1.0
    while hji_scalar(hi, lp, le, rp, re) < c:
        hi *= 2.0
    return brentq(lambda x: float(hji_scalar(x, lp, le, rp, re)) - c, 0.0, hi, xtol=1e-300, rtol=4 * EPS)


@pytest.mark.parametrize("game", GAMES)
def test_the_asymptotes_written_here_are_those_of_G(game):
    lp, le, rp, re = game
    c2, beta = _asymptotes(*game)
    # small p: G / p^2 = c2 (1 + O(p^2)); Richardson on p and p/2 removes the p^2 term
    p = 0.02 * min(rp, re)
    g1, g2 = float(hji_scalar(p, *game)) / p**2, float(hji_scalar(p / 2, *game)) / (p / 2) ** 2
    assert (4 * g2 - g1) / 3 == pytest.approx(c2, rel=1e-6)
    # large p: G - (lam_p - lam_e) p -> beta, the rest e^{-p / rp} + e^{-p / re} < 1e-17 at p = 40 max(r)
    P = 40.0 * max(rp, re)
    assert float(hji_scalar(P, *game)) - (lp - le) * P == pytest.approx(beta, abs=1e-12 * (lp - le) * P)


@pytest.mark.parametrize("game", GAMES)
def test_the_start_is_the_asymptote_root_with_the_smaller_residual(game):
    lp, le, rp, re = game
    c2, beta = _asymptotes(*game)
    small, large = np.sqrt(C / c2), np.maximum((C - beta) / (lp - le), 0.0)
    res = lambda x: np.abs(np.asarray(hji_scalar(x, *game)) - C)  # noqa: E731
    want = np.where(res(small) <= res(large), small, large)
    got = value_module._newton_start(C, lp, le, np.full(C.shape, rp), np.full(C.shape, re))
    np.testing.assert_allclose(got, want, rtol=1e-13, atol=0)
    # and it is a good start: within a few % of the root at the ends of the range
    for c, s in zip(C[[0, -1]], got[[0, -1]]):
        assert s == pytest.approx(_root(c, *game), rel=1e-3)


def test_a_large_asymptote_root_below_one_is_kept():
    # beta = 0.104 > 0: (c - beta) / (lam_p - lam_e) = 0.5 for c = beta + 0.05, where p / (2 r) >= 5, so
    # its residual (~1e-5) beats the small asymptote's (~0.09)
    game = (2.0, 1.9, 0.01, 0.05)
    lp, le, rp, re = game
    _, beta = _asymptotes(*game)
    c = np.array([beta + 0.05])
    got = value_module._newton_start(c, lp, le, np.full(1, rp), np.full(1, re))
    assert got[0] == pytest.approx(0.05 / (lp - le), rel=1e-12)
    assert 0 < got[0] < 1


@pytest.mark.parametrize("game", GAMES)
@pytest.mark.parametrize("factor", [1e-9, 1e-3, 0.5, 2.0, 1e3, 1e9])
def test_the_safeguard_brings_a_far_start_back_to_the_root(game, factor):
    """From a start ``factor`` times the root Newton alone overshoots (a start near 0, where G' ~ 0,
    jumps far right; a far right one can land at p < 0, on the mirror root): the bracket and the
    bisection must still give the root."""
    lp, le, rp, re = game
    n = len(C)
    ref = np.array([_root(c, *game) for c in C])
    got = value_module._newton_root(C, lp, le, np.full(n, rp), np.full(n, re), p0=factor * ref)
    np.testing.assert_allclose(got, ref, rtol=1e-12)
