"""delay.roots: clusters of candidates at the real axis and roots found by several candidates
(issue 13: a bug found while writing the mutation oracles of ``_resolve_clusters``).

Before the fix, a cluster of refined candidates around a multiple *real* root that held one
member with a tiny imaginary part (Newton from a complex collocation eigenvalue stalls about
``eps^(1/k)`` from a defective root, in any direction) counted the cluster's own mirror image
``conj(c)``, ``2 |Im c| ~ 1e-9`` away, as a neighbour: every circle was capped at ``0.4 * 2 |Im c|``,
no count came out, and the raw members were returned.  ``characteristic_roots`` then gave a
multiplicity-4 or -6 root as 3 to 5 scattered copies plus roots of the next cluster (e.g.
``A0 = -0.5 I + N``, ``A1 = b I``, tau = 0.5: 4 of the 6 copies of ``-2.5``).

Oracle: by construction.  ``a + b e^{-s tau}`` with ``b tau e^{-a tau} = -1/e`` has the double root
``s = a - 1/tau`` (``f = f' = 0`` there, ``f'' != 0``); ``A0 = a I + N`` (``N`` the nilpotent shift,
``n x n``) and ``A1 = b I`` give ``det Delta = f(s)^n``, so ``a - 1/tau`` is a root of multiplicity
``2 n`` and every other root of ``f`` has multiplicity ``n``.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

import uavgames.delay.roots as R
from uavgames.delay import characteristic_roots


def chain(a, tau, n):
    b = -np.exp(a * tau) / (np.e * tau)
    return a * np.eye(n) + np.diag(np.ones(n - 1), 1), b * np.eye(n)


@pytest.mark.parametrize("tau, a, n", [(0.5, -0.5, 3), (3.7, 0.0, 2), (3.7, 0.0, 3), (7.0, 0.7, 3),
                                       (1.0, 0.0, 2), (2.0, -2.0, 3)])
def test_defective_real_root_of_multiplicity_2n_is_returned_2n_times(tau, a, n):
    A0, A1 = chain(a, tau, n)
    r = a - 1.0 / tau
    res = characteristic_roots(A0, A1, tau, count=2 * n, method="general")
    assert res.converged and len(res.roots) == 2 * n
    # all 2n copies at the root (the contour centroid; Newton alone would stop ~eps^(1/2n) away)
    assert np.all(np.abs(res.roots - r) <= 1e-6 * (1 + abs(r)))
    assert np.all(res.roots.imag == 0.0)


def test_a_near_real_member_does_not_block_the_count():
    """A double real root at -1 (a = 0, b = -1/e, tau = 1) with a member Im = 2.7e-9: the circle is
    centred on the axis, counts 2 roots (the member's conjugate included), one real root twice."""
    ch = R._Char(np.array([[0.0]]), np.array([[-1.0 / np.e]]), 1.0, False)
    upper, dropped = R._resolve_clusters(ch, [complex(-1 - 2e-8), complex(-1, 2.7e-9)])
    # 3 candidate roots (the complex member stands for its pair) on a double root: one dropped
    assert len(upper) == 2 and dropped == 1
    assert all(z.imag == 0.0 and abs(z + 1) < 1e-10 for z in upper)
    upper, dropped = R._resolve_clusters(ch, [complex(-1, 7e-10), complex(-1, 8e-10)])
    assert len(upper) == 2 and dropped == 2
    assert all(z.imag == 0.0 and abs(z + 1) < 1e-10 for z in upper)


def test_a_close_complex_pair_near_the_axis_found_twice_stays_a_pair():
    """b = -(1 + d)/e, d = 1.25e-9: the double root at -1 splits into -1 +- 5e-5 j (simple roots).
    Two candidates on the upper one: a cluster at the axis whose circle counts 2 = the two distinct
    roots (r and conj r), each alone in its own small circle: r once, one candidate dropped."""
    b = -(1 + 1.25e-9) / np.e
    ch = R._Char(np.array([[0.0]]), np.array([[b]]), 1.0, False)
    r = complex(R._newton(ch, complex(-1.0, 5e-5))[0])
    assert abs(r - complex(-1, 5e-5)) < 1e-6 and abs(r + np.exp(-1) * (1 + 1.25e-9) * np.exp(-r)) < 1e-14
    upper, dropped = R._resolve_clusters(ch, [r, r])
    assert upper == [r] and dropped == 1


def test_two_close_roots_one_found_twice_stay_two():
    """Two real roots 1e-5 apart (b = -(1 - d)/e, d = 1.25e-11, by brentq), the upper one found by
    two candidates: both roots kept, each once (before: a double root at their mean, 5e-6 off)."""
    d = 1.25e-11
    b = -(1 - d) / np.e
    f = lambda s: s - b * np.exp(-s)  # noqa: E731
    lo = brentq(f, -1.1, -1.0, xtol=1e-16)
    hi = brentq(f, -1.0, -0.9, xtol=1e-16)
    ch = R._Char(np.array([[0.0]]), np.array([[b]]), 1.0, False)
    zh = complex(R._newton(ch, hi + 1e-7)[0])
    zl = complex(R._newton(ch, lo - 1e-7)[0])
    assert abs(zh - hi) < 1e-9 and abs(zl - lo) < 1e-9
    upper, dropped = R._resolve_clusters(ch, [zh, zh, zl])
    assert upper == [zh, zl] and dropped == 1
    upper, dropped = R._resolve_clusters(ch, [zh, zl, zl, zh])
    assert upper == [zh, zl] and dropped == 2


def test_a_complex_double_root_off_the_axis_is_counted_around_itself():
    """A0 = N (2 x 2 shift), A1 = -0.5 I: det Delta = f(s)^2, f = s + 0.5 e^{-s}, whose root
    W0(-0.5) = -0.79 + 0.77 j is then double (defective).  The cluster is far from the axis
    (|Im| 0.77 against the 1e-4 grouping distance): the circle is centred on it, 2 copies at the
    centroid (a circle centred on the axis would hold no root)."""
    from scipy.special import lambertw

    r = complex(lambertw(-0.5, 0))
    A0 = np.diag([1.0], 1)
    A1 = -0.5 * np.eye(2)
    ch = R._Char(A0, A1, 1.0, False)
    upper, dropped = R._resolve_clusters(ch, [r + 1e-8, r - 1e-8j])
    assert dropped == 0 and len(upper) == 2
    assert all(abs(z - r) < 1e-12 for z in upper)
    res = characteristic_roots(A0, A1, 1.0, count=4, method="general")
    assert res.converged and len(res.roots) == 4
    want = [r, r, r.conjugate(), r.conjugate()]
    assert all(abs(z - w) < 1e-10 for z, w in zip(res.roots, want))
