"""delay._scalar: gaps found by mutation testing (issue 13 part 2).

Oracles: the scalar equation ``s = lam + mu e^{-s tau}`` itself (residuals; its principal-branch root from
scipy's Lambert W, refined by a Newton iteration written here), and the closed forms by hand:
``|j w - lam| = |mu|`` for a crossing, ``|mu| / |j w - lam|`` for the radius, ``|mu / lam|`` at w -> 0.
"""

from __future__ import annotations

import cmath
import math

import numpy as np
import pytest
from scipy.special import lambertw

from uavgames.delay._scalar import _polish, pair_crossings, pair_rho0, pair_sup


def _root(lam, mu, tau):
    s = lam + complex(lambertw(mu * tau * cmath.exp(-lam * tau), 0)) / tau
    for _ in range(50):
        e = mu * cmath.exp(-s * tau)
        s = s - (s - lam - e) / (1 + tau * e)
    return s


@pytest.mark.parametrize("lam, mu, tau", [(-1.0, -2.0, 1.0), (complex(-0.5, 2.0), complex(-1.0, 0.5), 0.7)])
@pytest.mark.parametrize("rel", [1e-3, 1e-6])
def test_polish_lands_on_the_root_from_a_perturbed_start(lam, mu, tau, rel):
    s0 = _root(lam, mu, tau)
    assert abs(s0 - lam - mu * cmath.exp(-s0 * tau)) < 1e-13
    s = _polish(lam, mu, tau, s0 * (1 + rel))
    assert abs(s - s0) <= 1e-12 * abs(s0)


def test_polish_keeps_a_root_that_is_already_exact():
    s0 = _root(-1.0, -2.0, 1.0)
    assert abs(_polish(-1.0, -2.0, 1.0, s0) - s0) <= 1e-15 * abs(s0)


def _tau(lam, mu, w):
    return ((-cmath.phase((1j * w - lam) / mu)) % (2 * math.pi)) / w


def test_crossings_of_every_pair_are_listed():
    """Pairs: mu = 0 (none), disc < 0 (none: |mu| < |Re lam|), mu = 1 with lam = -0.5 (w = sqrt(0.75)),
    a tangent pair |mu| = |Re lam| (w = Im lam = 2), and lam = -1, mu = -2 (w = sqrt(3))."""
    lam = np.array([-1.0, -3.0, -0.5, complex(-1.0, 2.0), -1.0], dtype=complex)
    mu = np.array([0.0, 1.0, 1.0, 1.0, -2.0], dtype=complex)
    got = sorted(pair_crossings(lam, mu))
    exp = sorted([(_tau(-0.5, 1.0, math.sqrt(0.75)), math.sqrt(0.75)), (_tau(complex(-1, 2), 1.0, 2.0), 2.0),
                  (_tau(-1.0, -2.0, math.sqrt(3.0)), math.sqrt(3.0))])
    assert len(got) == 3
    for (t, w), (te, we) in zip(got, exp):
        assert w == pytest.approx(we, rel=1e-12) and t == pytest.approx(te, rel=1e-12)


def test_sup_of_every_pair():
    """|mu| / |j w - lam| is largest at w = Im lam (clamped to the range): lam = -2 + 3j, mu = 1: 1/2 at
    w = 3; lam = -1 + 3j, mu = 0.9: 0.9 at w = 3 (|j w - lam| = 1 there); lam on the axis: inf."""
    b, w = pair_sup(np.array([-5.0, complex(-2.0, 3.0)]), np.array([0.0, 1.0]), 1e-3, 10.0)
    assert (b, w) == (pytest.approx(0.5, rel=1e-15), 3.0)
    b, w = pair_sup(np.array([complex(-1.0, 3.0)]), np.array([0.9]), 1e-3, 10.0)
    assert b == pytest.approx(0.9, rel=1e-15) and w == 3.0
    b, w = pair_sup(np.array([complex(0.0, 3.0)]), np.array([0.5]), 1e-3, 10.0)
    assert math.isinf(b) and w == 3.0


def test_rho0_of_a_pair_is_mu_over_lam():
    assert pair_rho0(np.array([1.0 + 0j]), np.array([2.0 + 0j])) == pytest.approx(2.0, rel=1e-15)
    assert pair_rho0(np.array([2.0 + 0j, -4.0 + 0j]), np.array([3.0 + 0j, 1.0 + 0j])) == pytest.approx(1.5)
    assert math.isinf(pair_rho0(np.array([0.0 + 0j]), np.array([1.0 + 0j])))
