"""delay._scalar against the scalar equation and its closed forms (issue 13, mutation review of the small modules).

Oracles: residuals of ``s = lam + mu e^{-s tau}`` and a Newton iteration written here; roots of three
neighbouring equations (``-mu``, ``-lam``, ``e^{+s tau}``) from scipy's Lambert W as polish starts; the
omega constant ``W(1) = 0.5671432904097838``; the crossing conditions ``|j w - lam| = |mu|`` and
``e^{-j w tau} = (j w - lam) / mu`` with ``tau`` in ``[0, 2 pi / w)``; the documented branch count and the
documented limits of the closed form (``|Re lam tau| <= 600``, ``z = mu tau e^{-lam tau}`` finite and non-zero).
"""

from __future__ import annotations

import cmath
import math

import numpy as np
import pytest
from scipy.special import lambertw

from uavgames.delay._scalar import _polish, pair_crossings, pair_roots, scalar_roots

OMEGA = 0.5671432904097838  # W(1), the omega constant: Omega e^Omega = 1


def _f(s, lam, mu, tau):
    return s - lam - mu * cmath.exp(-s * tau)


def _newton(s, lam, mu, tau, sign=-1.0, n=60):
    """Newton on s - lam - mu e^{sign s tau}."""
    for _ in range(n):
        e = mu * cmath.exp(sign * s * tau)
        s = s - (s - lam - e) / (1.0 - sign * tau * e)
    return s


def _wrong_roots(lam, mu, tau):
    """Roots of three neighbouring equations: s = lam - mu e^{-s tau}, s = -lam + mu e^{-s tau},
    s = lam + mu e^{+s tau} (principal branches, refined)."""
    s3 = _newton(lam + complex(lambertw(-mu * tau * cmath.exp(-lam * tau))) / tau, lam, -mu, tau)
    s4 = _newton(-lam + complex(lambertw(mu * tau * cmath.exp(lam * tau))) / tau, -lam, mu, tau)
    s5 = _newton(lam - complex(lambertw(-mu * tau * cmath.exp(lam * tau))) / tau, lam, mu, tau, sign=1.0)
    assert abs(s3 - lam + mu * cmath.exp(-s3 * tau)) < 1e-12
    assert abs(s4 + lam - mu * cmath.exp(-s4 * tau)) < 1e-12
    assert abs(s5 - lam - mu * cmath.exp(s5 * tau)) < 1e-12
    return s3, s4, s5


@pytest.mark.parametrize("lam, mu, tau", [(-1.0, 0.5, 1.0), (-1.0 + 0j, -2.0 + 0j, 1.0),
                                          (complex(-0.5, 2.0), complex(-1.0, 0.5), 0.7)])
def test_polish_improves_on_any_start_where_a_newton_step_does(lam, mu, tau):
    """From a start where one Newton step (written here) lowers |f|, the polished point has a lower |f| than
    the start: the best iterate is kept, and it is not the start."""
    for s0 in _wrong_roots(lam, mu, tau):
        e = mu * cmath.exp(-s0 * tau)
        s1 = s0 - (s0 - lam - e) / (1.0 + tau * e)
        if abs(_f(s1, lam, mu, tau)) >= abs(_f(s0, lam, mu, tau)):
            continue  # this start is not a test of the rule
        r = _polish(lam, mu, tau, s0)
        assert abs(_f(r, lam, mu, tau)) <= abs(_f(s1, lam, mu, tau)) < abs(_f(s0, lam, mu, tau))


def test_polish_never_returns_a_worse_point():
    lam, mu, tau = -1.0, -2.0, 1.0
    for s0 in _wrong_roots(lam, mu, tau):
        r = _polish(lam, mu, tau, s0)
        assert abs(_f(r, lam, mu, tau)) <= abs(_f(s0, lam, mu, tau))


def test_polish_at_a_zero_derivative_returns_the_start():
    """f'(s) = 1 + tau mu e^{-s tau} = 0 at s = 0 for mu = -1, tau = 1: no Newton step; the start is kept."""
    for lam in (-0.5, complex(-0.5, 1.0)):
        r = _polish(lam, -1.0, 1.0, 0j)
        assert r == 0j


def test_roots_of_the_omega_equation():
    """s = 0 + e^{-s}: z = 1, principal root W(1) = Omega (the real root)."""
    r = scalar_roots(0.0, 1.0, 1.0, 2)
    assert r is not None and len(r) == 9
    real = [z for z in r if abs(z.imag) < 1e-12]
    assert len(real) == 1 and real[0].real == pytest.approx(OMEGA, rel=1e-15)
    for z in r:
        assert abs(_f(z, 0.0, 1.0, 1.0)) <= 1e-13 * (1 + abs(z))


@pytest.mark.parametrize("count", [0, 1, 3, 6])
@pytest.mark.parametrize("lam, mu, tau", [(-1.0, -2.0, 1.0), (complex(-0.5, 2.0), complex(-1.0, 0.5), 0.7)])
def test_branch_count_and_the_rightmost_roots(lam, mu, tau, count):
    """The branches |k| <= count + 2 are taken (2 count + 5 roots, all finite here); they are distinct roots of
    the equation, and they contain the count rightmost roots (those of 40 branches, each refined here)."""
    r = scalar_roots(lam, mu, tau, count)
    assert r is not None and len(r) == 2 * count + 5
    z = mu * tau * cmath.exp(-lam * tau)
    ref = sorted((_newton(lam + complex(lambertw(z, k)) / tau, lam, mu, tau) for k in range(-40, 41)),
                 key=lambda s: -s.real)
    for s in r:
        assert abs(_f(s, lam, mu, tau)) <= 1e-12 * (1 + abs(s))
    assert min(abs(a - b) for i, a in enumerate(r) for b in r[i + 1:]) > 1e-3
    for s in ref[:count]:
        assert min(abs(s - q) for q in r) <= 1e-10 * (1 + abs(s))


def test_limits_of_the_closed_form():
    # |Re lam tau| = 650 > 600 without an overflow of z (e^{-650} = 5e-283): no closed form, by the rule
    assert scalar_roots(65.0, 1.0, 10.0, 2) is None
    assert scalar_roots(-65.0, 1.0, 10.0, 2) is None
    # |Re lam tau| = 600 exactly, and = 500 with |Re lam / tau| = 2000: the closed form is used and solves it
    for lam, mu, tau in [(-600.0, 1.0, 1.0), (-1000.0, 1.0, 0.5), (600.0, 1e-3, 1.0)]:
        r = scalar_roots(lam, mu, tau, 2)
        assert r is not None and len(r) == 9
        for s in r:
            assert abs(_f(s, lam, mu, tau)) <= 1e-12 * (abs(lam) + abs(s))
    # tau = 0 and a z that under- or overflows (|Re lam tau| small): None
    assert scalar_roots(-1.0, 1.0, 0.0, 2) is None
    assert scalar_roots(-1.0, 1e-300, 1e-30, 2) is None  # z = 1e-330 -> 0
    assert scalar_roots(0.0, 1e300, 1e10, 2) is None  # z = inf
    # z = (finite, inf): mu tau = 1.15e154 (1 + j), e^{-lam tau} = e^{355} e^{j pi / 4}
    lam = complex(-355.0, -math.pi / 4)
    mu = 1.15e154 * (1 + 1j)
    z = mu * cmath.exp(-lam)
    assert math.isfinite(z.real) and math.isinf(z.imag)
    assert scalar_roots(lam, mu, 1.0, 2) is None
    # mu = 0: the single root lam
    assert scalar_roots(complex(-1.0, 2.0), 0.0, 1.0, 3) == [complex(-1.0, 2.0)]


def test_pair_roots_of_a_real_and_a_complex_pair():
    lam, mu, tau = np.array([-1.0 + 0j]), np.array([-2.0 + 0j]), 1.0
    r = pair_roots(lam, mu, tau, 2)
    assert r is not None
    for s in r:
        assert abs(_f(s, -1.0, -2.0, 1.0)) <= 1e-12 * (1 + abs(s))
    assert sorted(r, key=lambda s: (s.real, s.imag)) == sorted([s.conjugate() for s in r],
                                                                key=lambda s: (s.real, s.imag))
    l2, m2 = complex(-0.5, 2.0), complex(-1.0, 0.5)
    r2 = pair_roots(np.array([l2, l2.conjugate()]), np.array([m2, m2.conjugate()]), 0.7, 2)
    assert r2 is not None and len(r2) == 18
    for s in r2[:9]:
        assert abs(_f(s, l2, m2, 0.7)) <= 1e-12 * (1 + abs(s))
    for s in r2[9:]:
        assert abs(_f(s, l2.conjugate(), m2.conjugate(), 0.7)) <= 1e-12 * (1 + abs(s))
    assert pair_roots(np.array([65.0 + 0j]), np.array([1.0 + 0j]), 10.0, 2) is None
    assert pair_roots(np.array([65.0 + 2j, 65.0 - 2j]), np.array([1.0 + 0j, 1.0 + 0j]), 10.0, 2) is None


def _check_crossing(lam, mu, tau, w):
    assert w > 0 and 0 <= tau < 2 * math.pi / w * (1 + 1e-14)
    assert abs(abs(1j * w - lam) - abs(mu)) <= 1e-12 * (1 + abs(mu))
    assert abs(1j * w - lam - mu * cmath.exp(-1j * w * tau)) <= 1e-12 * (1 + abs(lam) + abs(mu))


def test_both_crossings_of_a_complex_eigenvalue_with_a_complex_mu():
    """lam = -1 + 3j, |mu| = 2: w = 3 +- sqrt(3), both > 0; mu = 2 e^{0.7 j}: the phase of mu matters."""
    lam = complex(-1.0, 3.0)
    for mu in (2.0 + 0j, 2.0 * cmath.exp(0.7j), 2.0 * cmath.exp(-2.1j)):
        got = sorted(pair_crossings(np.array([lam]), np.array([mu])), key=lambda c: c[1])
        assert len(got) == 2
        for (tau, w), we in zip(got, (3.0 - math.sqrt(3.0), 3.0 + math.sqrt(3.0))):
            assert w == pytest.approx(we, rel=1e-14)
            _check_crossing(lam, mu, tau, w)


def test_a_crossing_at_a_frequency_of_the_order_of_the_zero_floor():
    """w <= 1e-12 (1 + |lam| + |mu|) counts as w = 0 (not a crossing; s = 0 is handled elsewhere): with
    lam = -1 + c j, |mu| = 1 (tangent: w = c) the floor is 3e-12."""
    one = np.array([1.0 + 0j])
    assert pair_crossings(np.array([complex(-1.0, 2e-12)]), one) == []
    assert pair_crossings(np.array([complex(-1.0, 0.0)]), one) == []
    (tau, w), = pair_crossings(np.array([complex(-1.0, 3.5e-12)]), one)
    assert w == 3.5e-12 and tau == pytest.approx(0.0, abs=1e-9)
