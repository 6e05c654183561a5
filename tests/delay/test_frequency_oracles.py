"""delay.frequency against independent oracles (issue 13, mutation review of margin/frequency).

Oracles: the spectral radius of ``(j w I - A0)^-1 beta A1`` evaluated directly (numpy eigvals on a
dense frequency grid, refined by a bounded minimiser on that direct evaluation); spectral mapping of
a matrix built from known eigenvalues (``sup_w |mu| / |j w - mu| = |mu| / |Re mu|`` at ``w = Im mu``);
the scalar closed-form delay margin; and the documented tolerance rules (Hurwitz: spectral abscissa
``< -tol``; marginal: ``|Re| <= tol``; ``tol = AXIS_RTOL max(1, ||A0|| + ||A1||)``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import uavgames.delay.frequency as frequency
from uavgames.delay import beta_max_delay_independent, sup_rho


# ----------------------------------------------------------------------------- oracles
def _rho_direct(A0, A1, ws):
    """rho((j w I - A0)^-1 A1) for every w of ws (a batched solve and eigvals, nothing of the code under test)."""
    ws = np.atleast_1d(np.asarray(ws, dtype=float))
    n = A0.shape[0]
    M = 1j * ws[:, None, None] * np.eye(n) - A0
    K = np.linalg.solve(M, np.broadcast_to(A1.astype(complex), (ws.size, n, n)))
    return np.max(np.abs(np.linalg.eigvals(K)), axis=1)


def _sup_direct(A0, A1, lo=1e-3, hi=50.0):
    """max over w in [lo, hi] of the direct radius: a 20001-point log grid, then bounded Brent."""
    ws = np.geomspace(lo, hi, 20001)
    vals = _rho_direct(A0, A1, ws)
    k = int(np.argmax(vals))
    assert 0 < k < ws.size - 1, "the oracle's maximum is at an end of its grid"
    res = minimize_scalar(lambda w: -float(_rho_direct(A0, A1, w)[0]), bounds=(ws[k - 1], ws[k + 1]),
                          method="bounded", options={"xatol": 1e-13})
    return -float(res.fun), float(res.x)


def _with_eigenvalues(pairs, seed=0):
    """Q D Q^T with D = blockdiag([[a, b], [-b, a]]) (eigenvalues a +- j b) and a random orthogonal Q:
    one dense block whose eigenvalues are known to rounding."""
    n = 2 * len(pairs)
    D = np.zeros((n, n))
    for k, (a, b) in enumerate(pairs):
        D[2 * k:2 * k + 2, 2 * k:2 * k + 2] = [[a, b], [-b, a]]
    Q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(n, n)))
    return Q @ D @ Q.T


NON_COMMUTING = [
    (np.array([[-0.2, 3.0], [-3.0, -0.2]]), np.array([[0.3, 0.1], [-0.2, 0.25]]), 0.5),
    (np.array([[-0.3, 2.0, 0.0], [-2.0, -0.2, 1.0], [0.3, 0.0, -0.8]]),
     np.array([[0.2, 0.0, 0.1], [0.0, -0.3, 0.0], [0.1, 0.2, 0.1]]), 1.0),
]


# ----------------------------------------------------------------------------- swept radius
@pytest.mark.parametrize("method", ["auto", "general"])
@pytest.mark.parametrize("case", range(len(NON_COMMUTING)))
def test_sup_of_a_non_commuting_pair_against_the_direct_radius(case, method):
    """A0, A1 that do not commute (the swept path with the rank factorisation of A1): the sup over w > 0,
    where it is reached, and the w -> 0 limit rho(A0^-1 beta A1), against the radius computed directly."""
    A0, A1, beta = NON_COMMUTING[case]
    assert not np.allclose(A0 @ A1, A1 @ A0)
    v, w = _sup_direct(A0, beta * A1)
    r = sup_rho(A0, beta, A1=A1, method=method)
    assert r.max_positive_omega == pytest.approx(v, rel=1e-9)
    assert r.omega_peak == pytest.approx(w, rel=1e-5)
    lim0 = float(np.max(np.abs(np.linalg.eigvals(np.linalg.solve(A0, beta * A1)))))
    assert r.limit_at_zero == pytest.approx(lim0, rel=1e-12)
    assert r.sup_rho == pytest.approx(max(v, lim0), rel=1e-9)


def test_a_narrow_peak_next_to_a_broad_rise_is_refined():
    """rho(w) = max_k |mu_k| / |j w - mu_k| (A1 = J, one dense block, method='general', a coarse grid of
    40 points on [0.1, 100]).  Seven eigenvalues sit on consecutive grid points with peak heights
    20, 30, 40, 50, 40, 30, 20 (one grid maximum with three rising and three falling points around it);
    the highest peak, |mu| / |Re mu| = 1000, is narrower than the grid and lies between two grid points
    just after them, where the grid shows only 12.  The sup is that peak: only the grid's local maxima
    may be refined, or the rise and fall of the broad part crowd it out."""
    ws = np.geomspace(0.1, 100.0, 40)
    c = 22
    pairs = []
    for i, h in zip(range(c - 3, c + 4), [20, 30, 40, 50, 40, 30, 20]):
        b = float(ws[i])
        pairs.append((-b / math.sqrt(h * h - 1.0), b))
    p = c + 3
    bn = float(ws[p + 1] * (ws[p + 2] / ws[p + 1]) ** 0.55)
    pairs.append((-bn / math.sqrt(1000.0 ** 2 - 1.0), bn))
    J = _with_eigenvalues(pairs, seed=1)
    vals = _rho_direct(J, J, ws)  # the grid as the sweep sees it (direct radius)
    assert vals[p + 2] < 13.0 and vals[p + 2] > vals[p + 1] and vals[p + 2] < vals[p]
    r = sup_rho(J, 1.0, method="general", omega_min=0.1, omega_max=100.0, n_grid=40)
    assert r.max_positive_omega == pytest.approx(1000.0, rel=1e-9)
    assert r.omega_peak == pytest.approx(bn, rel=1e-7)


def test_zero_gain_of_a_swept_commuting_block_has_radius_zero():
    """beta = 0 with A1 = J (spectral-mapping sweep of a dense block): rho = 0 at every w, certified."""
    J = _with_eigenvalues([(-0.5, 2.0)], seed=2)
    r = sup_rho(J, 0.0, method="general")
    assert r.max_positive_omega == 0.0 and r.sup_rho == 0.0 and r.limit_at_zero == 0.0
    assert r.delay_independent


@pytest.mark.parametrize("beta", [0.5, -0.8])
def test_a_clustered_block_with_a1_equal_to_j(beta):
    """J with eigenvalues -1 +- 1e-4 j (one cluster, swept by spectral mapping under method='auto'):
    sup = |beta| |mu| / |Re mu| = |beta| sqrt(1 + 1e-8) at w = 1e-4, above the limit |beta| at w -> 0."""
    J = np.array([[-1.0, 1e-4], [-1e-4, -1.0]])
    r = sup_rho(J, beta)
    assert r.max_positive_omega == pytest.approx(abs(beta) * math.sqrt(1 + 1e-8), rel=1e-12)
    assert r.omega_peak == pytest.approx(1e-4, rel=1e-3)
    assert r.limit_at_zero == abs(beta)


def test_an_eigenvalue_on_the_axis_gives_an_infinite_sup():
    """J = [[0, 2], [-2, 0]] (eigenvalues +-2j, one commuting pair), beta = 0.5: rho(w) = |beta| 2 / |w - 2|
    has a pole at w = 2, so the sup over w > 0 is infinite, there."""
    r = sup_rho(np.array([[0.0, 2.0], [-2.0, 0.0]]), 0.5)
    assert math.isinf(r.max_positive_omega) and math.isinf(r.sup_rho)
    assert r.omega_peak == pytest.approx(2.0, rel=1e-12)
    assert not r.delay_independent and not r.a0_hurwitz


# ----------------------------------------------------------------------------- the certificate's rules
def test_a_limit_above_one_is_not_certified_on_a_restricted_range():
    """x' = -x - 1.5 x(t - tau): rho(w) = 1.5 / |j w + 1| -> 1.5 as w -> 0, so the test fails; on
    [2, 10] every rho < 1, but the limit still decides.  The delay margin is finite (closed form
    arccos(-a/b) / sqrt(b^2 - a^2), a = -1, b = -1.5), so certifying would be wrong."""
    a, b = -1.0, -1.5
    w = math.sqrt(b * b - a * a)
    tau = math.acos(-a / b) / w
    assert abs(1j * w - a - b * np.exp(-1j * w * tau)) < 1e-12
    r = sup_rho([[a]], 1.5, A1=[[-1.0]], omega_min=2.0, omega_max=10.0)
    assert r.limit_at_zero == pytest.approx(1.5, rel=1e-14)
    assert r.max_positive_omega == pytest.approx(1.5 / math.sqrt(5.0), rel=1e-12)
    assert r.a0_hurwitz and r.sum_hurwitz and not r.delay_independent


def test_abscissa_exactly_at_minus_the_tolerance_is_not_hurwitz():
    """J = [[-1e-9]]: abscissa -1e-9 = -tol (tol = 1e-9 max(1, 1e-9)); Hurwitz needs abscissa < -tol."""
    r = sup_rho([[-1e-9]])
    assert r.a0_hurwitz is False and not r.delay_independent
    b = beta_max_delay_independent([[-1e-9]])
    assert (b.beta_max, b.rho_star, b.interval) == (0.0, math.inf, "none (J is not Hurwitz)")


@pytest.mark.parametrize("sign", [-1.0, 0.0, 1.0])
def test_a_sum_on_the_edge_of_the_axis_tolerance_is_marginal(sign):
    """A0 + A1 = [[e, 0.4], [-0.4, e]] with e = sign 1e-9 (eigenvalues e +- 0.4 j exactly, sigma_min 0.4, not
    singular); ||A0|| + ||A1|| < 1, so tol = 1e-9 and |Re| <= tol: marginal at tau = 0, not Hurwitz."""
    e = sign * 1e-9
    A0 = np.array([[e, 0.3], [-0.3, e]])
    A1 = np.array([[0.0, 0.1], [-0.1, 0.0]])
    r = sup_rho(A0, 1.0, A1=A1)
    assert r.sum_hurwitz is False and r.sum_marginal is True and not r.delay_independent


def test_beta_max_checks_both_boundaries_on_its_own_grid(monkeypatch):
    """J with real eigenvalues (the sup is the limit 1 at w -> 0, not attained): beta_max = 1 and both ends
    are re-checked by sup_rho; every call uses the n_grid it was given."""
    calls = []
    real = frequency.sup_rho

    def spy(*args, **kwargs):
        calls.append(kwargs.get("n_grid"))
        return real(*args, **kwargs)

    monkeypatch.setattr(frequency, "sup_rho", spy)
    b = frequency.beta_max_delay_independent(np.array([[-1.0, 0.5], [0.0, -2.0]]), n_grid=50)
    assert b.beta_max == pytest.approx(1.0, rel=1e-12)
    assert b.plus_boundary_certified is True and b.minus_boundary_certified is False  # J (1 - 1) = 0
    assert calls == [50, 50, 50]


def test_sup_rho_names_beta_in_its_error():
    with pytest.raises(Exception, match="^beta must be a real number"):
        sup_rho([[-1.0]], 1j)
