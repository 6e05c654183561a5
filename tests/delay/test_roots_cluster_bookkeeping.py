"""delay.roots: bookkeeping of ``_resolve_clusters`` over several clusters (dropped counts add up, every
cluster is handled after one is kept as it is), the 1e-7 (1 + |c|) separation of distinct roots, and
the method argument of ``rightmost_roots`` (issue 13: mutation testing of the math core).

Oracles: the roots of ``s = -1 - 2 e^{-s}`` (Lambert W) and of ``s = b e^{-s}``,
``b = -(1 - d)/e``, whose two real roots near -1 are ``2 sqrt(2 d)`` apart (brentq, then Newton);
block-diagonal systems, whose roots are the union of their factors'.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import lambertw

import uavgames.delay.roots as R
from uavgames.delay import rightmost_roots
from uavgames.errors import ParameterError

R0 = complex(-1.0 + lambertw(-2.0 * np.exp(1.0), 0))
R1 = complex(-1.0 + lambertw(-2.0 * np.exp(1.0), 1))


def close_pair(d):
    """(b, upper, lower) real roots of s = b e^{-s}, b = -(1 - d)/e, refined by _newton."""
    b = -(1 - d) / np.e
    f = lambda s: s - b * np.exp(-s)  # noqa: E731
    lo = brentq(f, -1.1, -1.0, xtol=1e-16)
    hi = brentq(f, -1.0, -0.9, xtol=1e-16)
    ch = R._Char(np.array([[0.0]]), np.array([[b]]), 1.0, False)
    zh = complex(R._newton(ch, hi)[0])
    zl = complex(R._newton(ch, lo)[0])
    # the roots' own conditioning: eps / |f'| with |f'| ~ the separation
    assert abs(zh - hi) < 2e-9 and abs(zl - lo) < 2e-9
    return b, zh, zl


def two_factor_char(b):
    """diag(s + 1 + 2 e^{-s}, s - b e^{-s})."""
    return R._Char(np.diag([-1.0, 0.0]), np.diag([-2.0, b]), 1.0, False)


def test_dropped_counts_of_two_merged_clusters_add_up():
    ch = R._Char(np.array([[-1.0]]), np.array([[-2.0]]), 1.0, False)
    upper, dropped = R._resolve_clusters(ch, [R0, R0 + 1e-9, R1, R1 + 1e-9])
    assert dropped == 2 and len(upper) == 2
    assert abs(upper[0] - R0) < 1e-12 and abs(upper[1] - R1) < 1e-12


def test_dropped_counts_of_a_merged_and_a_kept_cluster_add_up():
    b, zh, zl = close_pair(1.25e-11)
    ch = two_factor_char(b)
    upper, dropped = R._resolve_clusters(ch, [R0, R0 + 1e-9, zh, zh, zl])
    assert dropped == 2
    assert len(upper) == 3 and abs(upper[0] - R0) < 1e-12 and upper[1:] == [zh, zl]


def test_clusters_after_a_kept_pair_are_still_resolved():
    b, zh, zl = close_pair(1.25e-11)
    ch = two_factor_char(b)
    upper, dropped = R._resolve_clusters(ch, [zh, zl, R0, R0 + 1e-9])
    assert upper[:2] == [zh, zl] and len(upper) == 3 and abs(upper[2] - R0) < 1e-12 and dropped == 1


def test_clusters_after_an_unconfirmed_one_are_still_handled(monkeypatch):
    monkeypatch.setattr(R, "_contour_moments", lambda ch, c, r, K=64: (math.nan, complex(math.nan), math.inf))
    ch = R._Char(np.array([[-1.0]]), np.array([[-2.0]]), 1.0, False)
    zs = [R0, R0 + 1e-9, R1, R1 + 1e-9]
    upper, dropped = R._resolve_clusters(ch, zs)
    assert upper == zs and dropped == 0


@pytest.mark.parametrize("sep, merged", [(1.0e-7, True), (1.6e-7, True), (2.5e-7, False)])
def test_distinct_roots_need_a_separation_of_1e_7_of_one_plus_modulus(sep, merged):
    """Two real roots ``sep`` apart at |c| = 1 (tolerance 2e-7): closer, they are one double root at
    their mean; farther, each is kept as it is."""
    b, zh, zl = close_pair(sep * sep / 8)
    assert abs(abs(zh - zl) - sep) < 0.05 * sep  # 1 - d is rounded
    ch = R._Char(np.array([[0.0]]), np.array([[b]]), 1.0, False)
    upper, dropped = R._resolve_clusters(ch, [zh, zl])
    assert dropped == 0 and len(upper) == 2
    if merged:
        assert all(abs(z - (zh + zl) / 2) < 1e-9 for z in upper)
    else:
        assert upper == [zh, zl]


def test_rightmost_roots_forwards_the_method():
    A0 = np.array([[-1.0, 0.5], [-0.3, -2.0]])
    A1 = np.array([[-0.5, 0.2], [0.1, -1.0]])
    with pytest.raises(ParameterError):
        rightmost_roots(A0, A1, 0.5, method="no-such-method")
