"""delay.roots: the rules of ``_newton_candidates`` (which collocation eigenvalues are refined, which
refined points are kept, how roots are counted) and a few small functions, checked on systems whose
roots are known independently (issue 13: mutation testing of the math core).

Oracles: the real root of ``s = a + b e^{-s}`` with ``b > 0`` (exactly one, ``f`` increasing) by
brentq; complex roots by Lambert W (scipy.special.lambertw); block-diagonal ``A0``, ``A1``, whose
roots are the union of the scalar factors'.  Where a rule is about what is done with a Newton result,
``_newton`` is replaced by a stub returning a chosen point (an exact root, or its conjugate).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import lambertw

import uavgames.delay.roots as R
from uavgames.delay import characteristic_matrix


def real_root(a, b=0.2, tau=1.0):
    return brentq(lambda s: s - a - b * np.exp(-s * tau), -30.0, 30.0, xtol=1e-15)


def diag_char(avals, bvals, tau=1.0):
    return R._Char(np.diag(avals), np.diag(bvals), tau, False)


def _real_parts(acc):
    return sorted((z.real for z, _ in acc), reverse=True)


def test_count_th_root_sets_the_stop_line():
    """count 2, real roots r1 = -0.626 > r2 = -0.972 > r3 = -0.985 of three factors: the stop line is
    5 % (of 1 + |r2|) below the 2nd root r2, so r3 is refined too (a line below r1 would stop it)."""
    avals = [-1.0, -1.5, -1.52]
    rs = [real_root(a) for a in avals]
    ch = diag_char(avals, [0.2] * 3)
    acc, dropped = R._newton_candidates(ch, np.array(rs, dtype=complex), 2)
    assert dropped == 0
    np.testing.assert_allclose(_real_parts(acc), rs, atol=1e-14)


def test_a_real_root_counts_once():
    """count 2 and two real roots r1 = -0.626, r2 = -1.80 (more than 5 % apart): a real root stands for
    one root, so after r1 the count is not reached and r2 is refined."""
    avals = [-1.0, -3.0]
    rs = [real_root(a) for a in avals]
    acc, dropped = R._newton_candidates(diag_char(avals, [0.2, 0.2]), np.array(rs, dtype=complex), 2)
    assert dropped == 0
    np.testing.assert_allclose(_real_parts(acc), rs, atol=1e-14)
    assert all(z.imag == 0.0 for z, _ in acc)
    # count 1: r2 is below the line
    acc, _ = R._newton_candidates(diag_char(avals, [0.2, 0.2]), np.array(rs, dtype=complex), 1)
    assert len(acc) == 1


def test_lower_half_threshold_scales_with_one_plus_modulus():
    """A real root r = -3.48 (a = -10): a candidate with Im = -1e-9 (above -1e-9 (1 + |c|) = -4.5e-9) is
    refined as a real one; Im = -0.55e-8 (1 + |c|) / 1.0 ... below the line, is left to its conjugate."""
    r = real_root(-10.0)
    ch = diag_char([-10.0], [0.2])
    acc, dropped = R._newton_candidates(ch, np.array([complex(r + 1e-3, -1e-9)]), 1)
    assert len(acc) == 1 and acc[0][0].imag == 0.0 and abs(acc[0][0].real - r) < 1e-13
    # at |c| = 0.63 the line is -1.63e-9: Im = -2e-9 is below it (a line at -1e-9 (2 + |c|) is not)
    r = real_root(-1.0)
    acc, dropped = R._newton_candidates(diag_char([-1.0], [0.2]), np.array([complex(r, -2.0e-9)]), 1)
    assert acc == [] and dropped == 0


def test_small_imaginary_start_threshold_scales_with_one_plus_modulus():
    """A candidate with Im = 1e-9 at |c| = 3.5 is within 1e-9 (1 + |c|) of the axis: the start is
    real and the root real; one with Im = 1e-4 is refined in the complex plane and still lands on the
    real root (snapped to the axis)."""
    r = real_root(-10.0)
    ch = diag_char([-10.0], [0.2])
    for im in (1e-9, 4e-9, 1e-4):
        acc, dropped = R._newton_candidates(ch, np.array([complex(r + 1e-3, im)]), 1)
        assert dropped == 0 and len(acc) == 1
        assert acc[0][0].imag == 0.0 and abs(acc[0][0].real - r) < 1e-13


def test_drift_radius_is_a_tenth_of_one_plus_modulus():
    """Real root r = -0.626 (a = -1): a real candidate r + 0.12 is kept (0.1 (1 + |c|) = 0.15), one at
    r + 0.2 (|c| = 0.43, radius 0.143) is not: it converges to r, 0.2 away."""
    r = real_root(-1.0)
    ch = diag_char([-1.0], [0.2])
    acc, dropped = R._newton_candidates(ch, np.array([complex(r + 0.12)]), 1)
    assert dropped == 0 and abs(acc[0][0] - r) < 1e-14
    acc, dropped = R._newton_candidates(ch, np.array([complex(r + 0.2)]), 1)
    assert acc == [] and dropped == 1


def test_newton_that_leaves_the_drift_disc_is_dropped_even_if_it_comes_back():
    """From c = -0.8255 + 14.026 j (s = -1 - 2 e^{-s}) the iteration leaves the disc |s - c| <= 0.1 (1 + |c|)
    and ends on the root -1.953 + 14.070 j (Lambert W branch 2), 1.13 from c, inside the disc:
    dropped, since it did not stay near its candidate."""
    r2 = complex(-1.0 + lambertw(-2.0 * np.exp(1.0), 2))
    ch = diag_char([-1.0], [-2.0])
    c = complex(-0.8255, 14.026)
    assert abs(r2 - c) < 0.1 * (1 + abs(c))
    free, diverged, _ = R._newton(ch, c)  # without the drift limit it converges to r2
    assert not diverged and abs(free - r2) < 1e-13
    acc, dropped = R._newton_candidates(ch, np.array([c]), 1)
    assert acc == [] and dropped == 1


def _stub_newton(monkeypatch, z, diverged=False):
    monkeypatch.setattr(R, "_newton", lambda ch, s0, maxit=100, mult=1, max_drift=math.inf: (z, diverged, 0.0))


def test_a_diverged_newton_result_is_dropped_even_at_a_root(monkeypatch):
    r = real_root(-1.0)
    _stub_newton(monkeypatch, complex(r), diverged=True)
    acc, dropped = R._newton_candidates(diag_char([-1.0], [0.2]), np.array([complex(r)]), 1)
    assert acc == [] and dropped == 1


def test_a_root_found_in_the_lower_half_is_stored_as_its_conjugate(monkeypatch):
    """b = -(1 + 1e-6)/e: the close pair -1 +- 0.0014 j; from the upper candidate the (stubbed) Newton
    ends on the lower root, 0.0028 away (inside the drift disc): stored as the upper root."""
    b = -(1 + 1e-6) / np.e
    r = complex(lambertw(b, 0))
    assert 1e-3 < r.imag < 2e-3
    _stub_newton(monkeypatch, r.conjugate())
    acc, dropped = R._newton_candidates(diag_char([0.0], [b]), np.array([r]), 1)
    assert dropped == 0 and len(acc) == 1 and acc[0][0] == r


@pytest.mark.parametrize("im, snapped", [(2.0e-12, True), (4.0e-12, True), (5.0e-12, False)])
def test_imaginary_part_below_1e_12_of_one_plus_modulus_is_dropped(monkeypatch, im, snapped):
    """A Newton result r + j im next to the real root r = -3.48 (a = -10; 1e-12 (1 + |r|) = 4.48e-12):
    snapped to the axis below the line; a point just above it is stored as it is (2 roots counted)."""
    r = real_root(-10.0)
    _stub_newton(monkeypatch, complex(r, im))
    acc, dropped = R._newton_candidates(diag_char([-10.0], [0.2]), np.array([complex(r, im)]), 1)
    assert dropped == 0 and len(acc) == 1
    z = acc[0][0]
    assert (z.imag == 0.0) is snapped
    assert z.real == r


def test_characteristic_matrix_is_retarded_by_default():
    A0 = np.array([[-1.0, 0.5], [-0.3, -2.0]])
    A1 = np.array([[-0.5, 0.2], [0.1, -1.0]])
    s, tau = 0.4 + 1.3j, 0.8
    want = s * np.eye(2) - A0 - np.exp(-s * tau) * A1
    np.testing.assert_allclose(characteristic_matrix(A0, A1, tau, s), want, atol=1e-15)


def test_to_dict_of_a_result_without_roots():
    res = R.RootsResult(np.zeros(0, complex), (0,), np.zeros(0), True, 0, 1.0, False)
    d = res.to_dict()
    assert d["max_residual"] == 0.0 and d["roots"] == [] and d["nodes"] == [0]


def test_contour_moments_rejects_counts_away_from_an_integer():
    """A stub whose tr(Delta^-1 Delta') is alpha / (z - c): the trapezoid count is alpha exactly (up
    to rounding).  Counts within 0.25 of a positive integer (real and imaginary part) are accepted."""

    class Stub:
        def __init__(self, alpha, c):
            self.alpha, self.c = alpha, c

        def log_det_derivative(self, z):
            return self.alpha / (z - self.c)

    c = 0.3 + 0.2j
    for alpha, ok in [(1.0, True), (2.2, True), (1.8, True), (1.0 + 0.2j, True), (1.0 - 0.2j, True),
                      (1.3, False), (1.7, False), (1.0 + 0.3j, False), (2.0 - 0.3j, False),
                      (0.0, False), (0.2, False), (-1.0, False)]:
        m, cen, err = R._contour_moments(Stub(alpha, c), c, 0.5)
        assert math.isfinite(m) is ok, alpha
        if ok:
            assert m == round(alpha.real)
            assert abs(cen - c * alpha / m) < 1e-12  # sum of s tr = alpha c
    # err is |m1 - m1(K/2)| / m: for this integrand both sums are exact: err ~ rounding
    assert R._contour_moments(Stub(2.0, c), c, 0.5)[2] < 1e-14


def test_contour_error_estimate_of_a_double_root_is_divided_by_the_count():
    """Double root at -1 (a = 0, b = -1/e): a circle of radius 1.3 centred 0.9 to its right (ratio 0.69)
    has a K = 32 error of 1e-5: err = |sum_64 - sum_32| / 2, recomputed here."""
    ch = R._Char(np.array([[0.0]]), np.array([[-1.0 / np.e]]), 1.0, False)

    def dlog(s):
        return (1 - np.exp(-1.0 - s)) / (s + np.exp(-1.0 - s))

    c, rad = -0.1, 1.3
    sums = {}
    for K in (64, 32):
        th = 2 * np.pi * np.arange(K) / K
        e = np.exp(1j * th)
        z = c + rad * e
        sums[K] = (np.array([dlog(w) for w in z]) * e * z).sum() * rad / K
    m, centroid, err = R._contour_moments(ch, c, rad)
    assert m == 2.0 and abs(centroid - sums[64] / 2) < 1e-12
    assert abs(sums[64] - sums[32]) > 1e-8
    assert err == pytest.approx(abs(sums[64] - sums[32]) / 2, rel=1e-6)
