"""delay.roots: Newton on det Delta, the contour moments and the characteristic function, against
independent oracles (issue 13: mutation testing of the math core).

Oracles: the roots of the scalar DDE ``s = a + b e^{-s tau}`` in closed form,
``s_k = a + W_k(b tau e^{-a tau}) / tau`` (scipy.special.lambertw); a double root built by
construction (``a = 0, b = -1/e, tau = 1``: ``s = -1``, ``f(-1) = f'(-1) = 0``); real roots by
scipy's brentq; ``tr(Delta^-1 Delta')`` against a finite difference of ``log det Delta`` computed
here; the trapezoid sums of the argument principle recomputed here.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import lambertw

import uavgames.delay.roots as R

EPS = np.finfo(float).eps


def lw(a, b, tau, k):
    """Branch ``k`` of the roots of ``s - a - b e^{-s tau}``."""
    return complex(a + lambertw(b * tau * np.exp(-a * tau), k) / tau)


def char(a, b, tau=1.0, distributed=False):
    return R._Char(np.array([[float(a)]]), np.array([[float(b)]]), tau, distributed)


def f_scalar(s, a, b, tau):
    return s - a - b * np.exp(-s * tau)


# ----------------------------------------------------------------------------- _Char
@pytest.mark.parametrize("distributed", [False, True])
def test_delta_derivative_and_scale_by_hand(distributed):
    A0 = np.array([[-1.0, 0.5], [-0.3, -2.0]])
    A1 = np.array([[-0.5, 0.2], [0.1, -1.0]])
    tau = 0.7
    ch = R._Char(A0, A1, tau, distributed)
    s = 0.3 + 1.1j

    def c_of(s):
        return (1 - np.exp(-s * tau)) / s if distributed else np.exp(-s * tau)

    h = 1e-6
    dc = (c_of(s + h) - c_of(s - h)) / (2 * h)
    D, Dp, scale = ch.delta(s)
    np.testing.assert_allclose(D, s * np.eye(2) - A0 - c_of(s) * A1, atol=1e-14)
    np.testing.assert_allclose(Dp, np.eye(2) - dc * A1, atol=1e-9)
    n0, n1 = np.linalg.norm(A0, 2), np.linalg.norm(A1, 2)
    assert scale == pytest.approx(abs(s) + n0 + abs(c_of(s)) * n1, rel=1e-12)
    # tr(Delta^-1 Delta') = d/ds log det Delta
    def ld(s):
        return np.log(np.linalg.det(s * np.eye(2) - A0 - c_of(s) * A1))
    fd = (ld(s + h) - ld(s - h)) / (2 * h)
    assert abs(ch.log_det_derivative(s) - fd) < 1e-7
    assert ch.rel_residual(s) == pytest.approx(
        np.linalg.svd(D, compute_uv=False)[-1] / scale, rel=1e-12)


def test_coef_of_the_distributed_kernel_near_zero_and_its_derivative():
    ch = char(-1.0, 0.5, tau=2.0, distributed=True)
    c, dc = ch.coef(0.0)
    assert c == pytest.approx(2.0, abs=1e-14)  # (1 - e^{-s tau}) / s -> tau
    assert dc == pytest.approx(-2.0, abs=1e-12)  # d/ds -> -tau^2 / 2
    c, dc = char(-1.0, 0.5, tau=2.0).coef(0.25)
    assert c == pytest.approx(np.exp(-0.5), rel=1e-15) and dc == pytest.approx(-2 * np.exp(-0.5), rel=1e-15)


def test_log_det_derivative_singular_and_not_finite():
    ch = char(-1.0, 1.0)  # D(0) = 0 exactly
    assert ch.log_det_derivative(0.0) == complex(np.inf)
    big = char(-1.0, 1.0, tau=1.0)
    with np.errstate(over="ignore", invalid="ignore"):
        assert np.isnan(big.log_det_derivative(-800.0))  # e^{800} overflows
        assert big.rel_residual(-800.0) == math.inf
    assert ch.rel_residual(0.0) == 0.0


# ----------------------------------------------------------------------------- _newton
@pytest.mark.parametrize("k", [0, 1, 2, 3])
def test_newton_converges_to_each_lambert_branch(k):
    a, b = -1.0, -2.0
    r = lw(a, b, 1.0, k)
    z, diverged, step = R._newton(char(a, b), r + 0.05 + 0.05j)
    assert not diverged
    assert abs(z - r) <= 4 * EPS * (1 + abs(r))
    assert abs(f_scalar(z, a, b, 1.0)) < 1e-13 * (1 + abs(z))
    assert 0.0 <= step <= 4 * EPS * (1 + abs(z))


def test_newton_from_a_real_start_stays_real():
    a, b = -1.0, 0.2
    r = brentq(lambda s: f_scalar(s, a, b, 1.0), -2.0, 0.0, xtol=1e-15)
    z, diverged, step = R._newton(char(a, b), 0.3)
    assert not diverged and z.imag == 0.0 and abs(z.real - r) < 1e-14


def test_newton_real_start_with_complex_tr_keeps_the_real_axis():
    """Starting on the real axis of a system whose nearest roots are a complex pair (a = 0, b = -2:
    no real root near -0.5), the real iteration never leaves the axis (Im of every step dropped)."""
    a, b = 0.0, -2.0
    z, diverged, _ = R._newton(char(a, b), -0.5, maxit=3)
    assert z.imag == 0.0


def test_newton_exactly_singular_start_returns_it():
    # s = 0 makes Delta = 0 exactly: the start is a root, step 0, not diverged
    z, diverged, step = R._newton(char(-1.0, 1.0), 0.0)
    assert z == 0.0 and diverged is False and step == 0.0


def test_newton_on_a_double_root_multiplicity_one_and_two():
    """Double root s = -1 of s + e^{-1} e^{-s}.  With m = 1 the convergence is linear and stops near
    sqrt(eps); with the right multiplicity m = 2 it is quadratic and lands on it to rounding."""
    ch = char(0.0, -1.0 / np.e)
    z1, d1, _ = R._newton(ch, -0.9)
    z2, d2, _ = R._newton(ch, -0.9, mult=2)
    assert not d1 and not d2
    assert abs(z1 + 1) < 1e-6
    assert abs(z2 + 1) < 1e-6
    # after few steps (maxit 6) only the right multiplicity is already close
    z1, _, _ = R._newton(ch, -0.9, maxit=6)
    z2, _, _ = R._newton(ch, -0.9, maxit=6, mult=2)
    assert abs(z1 + 1) > 1e-3
    assert abs(z2 + 1) < 1e-6


def test_newton_maxit_is_the_number_of_steps():
    """x_{k+1} = x_k - f/f' by hand, 2 steps from a start far from the root."""
    a, b = -1.0, 0.2
    s0 = 2.0
    s = s0
    for _ in range(2):
        s = s - f_scalar(s, a, b, 1.0) / (1 + b * np.exp(-s))
    z, diverged, step = R._newton(char(a, b), s0, maxit=2)
    assert not diverged
    assert abs(z - s) < 1e-13
    # the last accepted step size is the second step
    s1 = s0 - f_scalar(s0, a, b, 1.0) / (1 + b * np.exp(-s0))
    assert step == pytest.approx(abs(s - s1), rel=1e-10)


def test_newton_drift_limit_marks_divergence_and_returns_the_start():
    """From s0 = 2 the first step moves 2.6 (to the real root -0.626); a drift limit of 1 stops there."""
    a, b = -1.0, 0.2
    z, diverged, step = R._newton(char(a, b), 2.0, max_drift=1.0)
    assert diverged is True
    assert z == 2.0 and step == math.inf  # nothing accepted yet
    z, diverged, _ = R._newton(char(a, b), 2.0, max_drift=3.0)
    assert diverged is False
    r = brentq(lambda s: f_scalar(s, a, b, 1.0), -2.0, 0.0, xtol=1e-15)
    assert abs(z - r) < 1e-14


def test_newton_step_cap_marks_divergence():
    """f(s) = s + 1 + e^{-s} (a = -1, b = -1): f'(s) = 1 - e^{-s} vanishes at s = 0, so from a start
    next to 0 the Newton step f/f' is huge (> 10 (1 + |s0|)): diverged, the start returned."""
    s0 = 1e-6
    step = f_scalar(s0, -1.0, -1.0, 1.0) / (1 - np.exp(-s0))
    assert abs(step) > 10 * (1 + s0)
    z, diverged, st = R._newton(char(-1.0, -1.0), s0)
    assert diverged is True and z == s0 and st == math.inf
    # a step below the cap is taken
    s0 = 0.3
    step = f_scalar(s0, -1.0, -1.0, 1.0) / (1 - np.exp(-s0))
    assert 5 < abs(step) < 10 * (1 + s0)
    z, diverged, _ = R._newton(char(-1.0, -1.0), s0, maxit=1)
    assert diverged is False and abs(z - (s0 - step)) < 1e-12


def test_newton_best_iterate_on_a_stall():
    """A defective double root with m = 1 stalls at the rounding floor: the returned iterate is the
    one with the smallest step, within sqrt-eps of the root, and the run is not marked diverged."""
    ch = char(0.0, -1.0 / np.e)
    z, diverged, step = R._newton(ch, -1.3)
    assert not diverged
    assert abs(z + 1) < 1e-6
    assert step < 1e-6


def test_newton_zero_tr_stops():
    """tr = 0 (Delta' = 0) at s = 0 of s + 1 + e^{-s}: no step is possible, the start is returned."""
    z, diverged, step = R._newton(char(-1.0, -1.0), 0.0)
    assert z == 0.0 and diverged is False and step == math.inf


# ----------------------------------------------------------------------------- _contour_moments
def _trapezoid(fun_dlog, c, r, K):
    th = 2 * np.pi * np.arange(K) / K
    e = np.exp(1j * th)
    z = c + r * e
    tr = np.array([fun_dlog(w) for w in z])
    return (tr * e).sum() * r / K, (tr * e * z).sum() * r / K


@pytest.mark.parametrize("k", [0, 1])
def test_contour_moments_of_one_simple_root(k):
    a, b = -1.0, -2.0
    r = lw(a, b, 1.0, k)
    m, centroid, err = R._contour_moments(char(a, b), r + 0.02 - 0.01j, 0.1)
    assert m == 1.0
    assert abs(centroid - r) < 1e-12
    assert 0.0 <= err < 1e-12


def test_contour_moments_of_a_double_root_and_its_error_estimate():
    ch = char(0.0, -1.0 / np.e)

    def dlog(s):
        return (1 - np.exp(-1.0) * np.exp(-s)) / (s + np.exp(-1.0) * np.exp(-s))

    for c, rad in [(-1.0, 0.1), (-0.97 + 0.02j, 0.3)]:
        m, centroid, err = R._contour_moments(ch, c, rad)
        assert m == 2.0
        assert abs(centroid + 1) < 1e-12
        _, s64 = _trapezoid(dlog, c, rad, 64)
        _, s32 = _trapezoid(dlog, c, rad, 32)
        assert err == pytest.approx(abs(s64 - s32) / 2, rel=1e-6, abs=1e-15)


def test_contour_moments_error_estimate_of_a_wide_circle():
    """A circle of radius 1.5 whose centre is 1.08 from the first root of s = -1 - 2 e^{-s} (ratio 0.72):
    K = 64 is accurate, K = 32 visibly not; err is |sum_64 - sum_32| / m."""
    a, b = -1.0, -2.0
    r0 = lw(a, b, 1.0, 0)

    def dlog(s):
        return (1 + b * np.exp(-s)) / f_scalar(s, a, b, 1.0)

    c, rad = r0 + 1.08, 1.5
    m, centroid, err = R._contour_moments(char(a, b), c, rad)
    m64, s64 = _trapezoid(dlog, c, rad, 64)
    _, s32 = _trapezoid(dlog, c, rad, 32)
    assert m == round(m64.real) == 1.0
    assert abs(centroid - s64) < 1e-12 and abs(centroid - r0) < 1e-8
    assert err == pytest.approx(abs(s64 - s32), rel=1e-6)
    assert err > 1e-10
    # K is the number of points
    m, centroid16, err16 = R._contour_moments(char(a, b), c, rad, K=16)
    _, s16 = _trapezoid(dlog, c, rad, 16)
    _, s8 = _trapezoid(dlog, c, rad, 8)
    assert err16 == pytest.approx(abs(s16 - s8) / max(m, 1.0), rel=1e-6)


def test_contour_moments_of_two_roots_is_their_mean():
    a, b = -1.0, -2.0
    r0, r1 = lw(a, b, 1.0, 0), lw(a, b, 1.0, 0).conjugate()
    m, centroid, err = R._contour_moments(char(a, b), complex(r0.real, 0.0), 3.2)
    assert m == 2.0
    assert abs(centroid - (r0 + r1) / 2) < 1e-12


@pytest.mark.parametrize("c, rad", [(-5.0, 0.1), (3.0, 0.5), (-0.09 + 1.5j, 0.1)])
def test_contour_without_a_root_is_unreliable(c, rad):
    m, centroid, err = R._contour_moments(char(-1.0, -2.0), c, rad)
    assert math.isnan(m) and math.isnan(centroid.real) and err == math.inf


def test_contour_through_a_singular_point_is_unreliable():
    # z = c + r e^{j 0} = 0 exactly: Delta(0) = 0, tr = inf
    m, centroid, err = R._contour_moments(char(-1.0, 1.0), -0.25, 0.25)
    assert math.isnan(m) and math.isnan(centroid.real) and err == math.inf


def test_contour_with_overflow_is_unreliable():
    # the circle reaches Re s = -800 where e^{-s} overflows
    with np.errstate(over="ignore", invalid="ignore"):
        m, _, err = R._contour_moments(char(-1.0, 1.0), -795.0, 6.0)
    assert math.isnan(m) and err == math.inf


def test_contour_moments_integer_tests_at_a_half_count():
    """A circle through a root: the trapezoid count is far from an integer or complex -> unreliable;
    just inside and just outside the count is 1 and nothing."""
    a, b = -1.0, 0.2
    r = brentq(lambda s: f_scalar(s, a, b, 1.0), -2.0, 0.0, xtol=1e-15)
    m_in, c_in, _ = R._contour_moments(char(a, b), r + 0.01, 0.02)
    assert m_in == 1.0 and abs(c_in - r) < 1e-12
    m_out, _, _ = R._contour_moments(char(a, b), r + 0.05, 0.02)
    assert math.isnan(m_out)
