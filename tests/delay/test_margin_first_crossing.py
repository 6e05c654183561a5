"""The delay margin is the *first* crossing, with the verification fallback off.

With ``verify=False`` nothing repairs a wrong candidate (a later crossing, a later branch
``tau + 2 pi k / w``), so the margin returned must equal the closed form and the method must be
the primary one (``'frequency-sweep'``).  With ``verify=True`` the same margin must come from the
primary method too (the ``'scan'`` fallback is for missed crossings, not for these systems).

Closed form, for commuting ``A0, A1`` (simultaneously diagonalisable, eigenpairs ``(l, m)`` on a
shared eigenvector): the characteristic equation splits into scalar ones.

* retarded ``s = l + m e^{-s tau}``: at ``s = j w``, ``|j w - l| = |m|`` gives
  ``w = Im l +- sqrt(|m|^2 - (Re l)^2)`` (``w > 0``; the conjugate pair gives the negative ones)
  and ``e^{-j w tau} = (j w - l) / m``, so ``tau = ((-arg((j w - l)/m)) mod 2 pi) / w``;
* distributed ``s^2 = l s + m (1 - e^{-s tau})``: at ``s = j w``,
  ``e^{-j w tau} = z = 1 + (w^2 + j w l) / m``, and ``|z| = 1`` is
  ``w^3 - 2 Im(l) w^2 + (|l|^2 + 2 Re m) w + 2 (Im m Re l - Re m Im l) = 0``; plus a real root
  through ``s = 0`` at ``tau = -l / m`` when that is real and > 0.

The margin is the smallest such ``tau``.  Only the public API (:func:`delay_margin` and its
result's fields) is used.
"""

from __future__ import annotations

import numpy as np
import pytest

from uavgames.delay import delay_margin


def _crossings_retarded(lams, mus):
    out = []
    for lam, mu in zip(lams, mus):
        lam, mu = complex(lam), complex(mu)
        disc = abs(mu) ** 2 - lam.real ** 2
        if disc < 0:
            continue
        for w in (lam.imag + np.sqrt(disc), lam.imag - np.sqrt(disc)):
            if w > 1e-9:
                z = (1j * w - lam) / mu
                out.append(((-np.angle(z)) % (2 * np.pi) / w, w))
    return sorted(out)


def _crossings_distributed(lams, mus):
    out = []
    for lam, mu in zip(lams, mus):
        lam, mu = complex(lam), complex(mu)
        coeffs = [1.0, -2 * lam.imag, abs(lam) ** 2 + 2 * mu.real, 2 * (mu.imag * lam.real - mu.real * lam.imag)]
        for w in np.roots(coeffs):
            if abs(w.imag) < 1e-9 and w.real > 1e-9:
                w = w.real
                z = 1 + (w * w + 1j * w * lam) / mu
                out.append(((-np.angle(z)) % (2 * np.pi) / w, w))
        t0 = -lam / mu
        if abs(t0.imag) < 1e-12 and t0.real > 0:
            out.append((t0.real, 0.0))
    return sorted(out)


def _commuting(lam_blocks, mu_blocks, seed):
    """A0 = V D0 V^-1, A1 = V D1 V^-1 with real block-diagonal D0, D1 whose blocks commute pairwise
    (scalars, or 2x2 ``[[a, b], [-b, a]]`` = eigenvalues a +- j b); returns A0, A1 and the eigenpairs."""
    n = sum(1 if np.isreal(x) else 2 for x in lam_blocks)
    D0, D1 = np.zeros((n, n)), np.zeros((n, n))
    lams, mus, i = [], [], 0
    for lam, mu in zip(lam_blocks, mu_blocks):
        if np.isreal(lam) and np.isreal(mu):
            D0[i, i], D1[i, i] = np.real(lam), np.real(mu)
            lams.append(complex(lam)), mus.append(complex(mu))
            i += 1
        else:
            lam, mu = complex(lam), complex(mu)
            D0[i:i + 2, i:i + 2] = [[lam.real, lam.imag], [-lam.imag, lam.real]]
            D1[i:i + 2, i:i + 2] = [[mu.real, mu.imag], [-mu.imag, mu.real]]
            # eigenvector (1, j): [[a, b], [-b, a]] (1, j) = (a + j b) (1, j) -- the pairs match
            lams += [lam, lam.conjugate()]
            mus += [mu, mu.conjugate()]
            i += 2
    rng = np.random.default_rng(seed)
    V = np.eye(n) + 0.3 * rng.normal(size=(n, n))
    Vi = np.linalg.inv(V)
    return V @ D0 @ Vi, V @ D1 @ Vi, lams, mus


def _check(m, expected, verify):
    tau, w = expected[0]
    assert m.stable_at_zero and not m.delay_independent
    assert m.method == "frequency-sweep"
    assert m.tau == pytest.approx(tau, rel=1e-8)
    assert m.omega == pytest.approx(w, rel=1e-7, abs=1e-9)
    if verify:
        assert m.verified_below is True and m.verified_above is True
    else:
        assert m.verified_below is None and m.verified_above is None
    # every first-branch crossing is listed, the margin first
    got = sorted(m.crossings)
    assert got[0] == pytest.approx((m.tau, m.omega))
    assert len(got) == len(expected)
    np.testing.assert_allclose([c[1] for c in got], [c[1] for c in expected], rtol=1e-3, atol=1e-6)
    np.testing.assert_allclose([c[0] for c in got], [c[0] for c in expected], rtol=1e-3)


@pytest.mark.parametrize("verify", [False, True])
@pytest.mark.parametrize("a, b", [(1.0, 2.0), (0.5, 3.0), (1.0, 1.1), (-0.5, 2.0)])
def test_scalar_retarded_first_crossing(a, b, verify):
    """x' = -a x - b x(t - tau), |a| < b, a + b > 0 (a < 0: unstable without feedback at tau = 0's
    x' = -(a+b) x, still stable; one crossing frequency w = sqrt(b^2 - a^2))."""
    exp = _crossings_retarded([-a], [-b])
    w = np.sqrt(b * b - a * a)
    assert exp[0] == pytest.approx((np.arccos(-a / b) / w, w))  # the textbook form
    _check(delay_margin([[-a]], [[-b]], verify=verify), exp, verify)


# Eigenpairs chosen so that the smallest delay is at neither the lowest nor the highest crossing
# frequency, nor in the first or last block: any "another candidate" mistake changes the margin.
RETARDED = [
    ([-1.0, -0.1, -9.0], [-2.0, -2.5, -9.5]),  # margin at the middle frequency, middle block
    ([-2.0, complex(-1.0, 2.0), -16.0], [-1.0, complex(-1.5, 0.5), -16.5]),  # middle; first block never crosses
    ([complex(-0.5, 3.0), -4.0, complex(-2.0, 0.5)], [complex(0.3, -1.0), -6.0, complex(-1.0, 2.0)]),  # 5 crossings
]


@pytest.mark.parametrize("verify", [False, True])
@pytest.mark.parametrize("case", range(len(RETARDED)))
def test_commuting_retarded_first_crossing(case, verify):
    A0, A1, lams, mus = _commuting(*RETARDED[case], seed=case)
    assert np.allclose(A0 @ A1, A1 @ A0)
    assert max((np.array(lams) + np.array(mus)).real) < 0  # stable at tau = 0
    exp = _crossings_retarded(lams, mus)
    assert len({round(w, 6) for _, w in exp}) >= 3
    if case < 2:
        assert min(w for _, w in exp) < exp[0][1] < max(w for _, w in exp)
    _check(delay_margin(A0, A1, verify=verify), exp, verify)


DISTRIBUTED = [
    ([-1.0, -2.0, -0.5], [-2.0, -5.0, -1.5]),
    ([-1.5, complex(-1.0, 1.0), -3.0], [-3.0, complex(-2.0, 0.5), -1.0]),
]


@pytest.mark.parametrize("verify", [False, True])
@pytest.mark.parametrize("case", range(len(DISTRIBUTED)))
def test_commuting_distributed_first_crossing(case, verify):
    A0, A1, lams, mus = _commuting(*DISTRIBUTED[case], seed=10 + case)
    assert max(np.array(lams).real) < 0  # x' = A0 x at tau = 0
    exp = _crossings_distributed(lams, mus)
    assert len(exp) >= 2
    m = delay_margin(A0, A1, distributed=True, verify=verify)
    assert m.distributed
    _check(m, exp, verify)


def test_the_oracle_is_a_root():
    """The closed-form crossings are characteristic roots s = j w of the commuting system at tau."""
    A0, A1, lams, mus = _commuting(*RETARDED[1], seed=1)
    for tau, w in _crossings_retarded(lams, mus):
        s = 1j * w
        M = s * np.eye(A0.shape[0]) - A0 - A1 * np.exp(-s * tau)
        assert np.linalg.svd(M, compute_uv=False)[-1] < 1e-9
    A0, A1, lams, mus = _commuting(*DISTRIBUTED[1], seed=11)
    for tau, w in _crossings_distributed(lams, mus):
        s = 1j * w
        integral = tau if w == 0 else (1 - np.exp(-s * tau)) / s
        M = s * np.eye(A0.shape[0]) - A0 - A1 * integral
        assert np.linalg.svd(M, compute_uv=False)[-1] < 1e-9
