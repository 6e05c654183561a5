"""delay.frequency: gaps found by mutation testing (issue 13 part 2).

Oracles: spectral mapping by hand (for ``A1 = J``: ``rho(w) = |beta| max_k |mu_k| / |j w - mu_k|``, whose
sup over ``w > 0`` for ``mu = a + j b`` is ``|mu| / |a|`` at ``w = b``), scalar closed forms, and the
definitions in the docstrings (Theorem 3's certificate, ``beta_max = 1 / sup rho``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from uavgames.delay import beta_max_delay_independent, sup_rho
from uavgames.errors import ShapeError


# ----------------------------------------------------------------------------- sup over w, swept
def _dense_with_eigenvalues(pairs, seed=0):
    """A dense real matrix (one strongly connected block) with eigenvalues a_k +- j b_k."""
    n = 2 * len(pairs)
    D = np.zeros((n, n))
    for k, (a, b) in enumerate(pairs):
        D[2 * k:2 * k + 2, 2 * k:2 * k + 2] = [[a, b], [-b, a]]
    rng = np.random.default_rng(seed)
    V = np.eye(n) + 0.2 * rng.normal(size=(n, n))
    return V @ D @ np.linalg.inv(V)


# five separate peaks, rising with frequency: the highest (|mu| / |a| = 100.01 at w = 5) is the last one
FIVE = [(-0.1, 1.0), (-0.1, 2.0), (-0.1, 3.0), (-0.1, 4.0), (-0.05, 5.0)]


@pytest.mark.parametrize("method", ["general", "auto"])
def test_sup_of_five_peaks_is_the_highest_peak_refined(method):
    """A1 = J: rho(w) = max_k |mu_k| / |j w - mu_k| peaks at w = b_k with height |mu_k| / |a_k|; the
    sup is the highest peak, found on the grid and refined (value to 1e-10, frequency to 1e-6)."""
    J = _dense_with_eigenvalues(FIVE, seed=3)
    heights = [math.hypot(a, b) / abs(a) for a, b in FIVE]
    k = int(np.argmax(heights))
    assert k == len(FIVE) - 1
    r = sup_rho(J, 1.0, method=method)
    assert r.max_positive_omega == pytest.approx(heights[k], rel=1e-10)
    assert r.sup_rho == pytest.approx(heights[k], rel=1e-10)
    assert r.omega_peak == pytest.approx(FIVE[k][1], rel=1e-6)
    assert r.limit_at_zero == 1.0 and not r.delay_independent


@pytest.mark.parametrize("beta", [0.3, 0.8])
def test_sup_of_one_peak_through_the_general_sweep(beta):
    """J = [[-a, b], [-b, -a]], A1 = J: sup = beta |mu| / a at w = b (above the limit beta at w -> 0)."""
    a, b = 0.4, 3.0
    J = np.array([[-a, b], [-b, -a]])
    r = sup_rho(J, beta, method="general")
    assert r.max_positive_omega == pytest.approx(beta * math.hypot(a, b) / a, rel=1e-10)
    assert r.omega_peak == pytest.approx(b, rel=1e-6)


def test_real_eigenvalues_swept_in_general_have_their_sup_at_w_to_0():
    """diag(-1, -2) (two 1 x 1 blocks, swept): rho(w) = beta / |1 + j w/|mu|| decreases, so every positive
    frequency stays below the limit beta; the sup is the limit, at omega_peak 0."""
    beta = 0.7
    r = sup_rho(np.diag([-1.0, -2.0]), beta, method="general")
    lo, hi = r.omega_searched
    assert r.max_positive_omega == pytest.approx(beta / abs(1 + 1j * lo / 2.0), rel=1e-9)
    assert r.max_positive_omega < beta
    assert r.sup_rho == beta and r.omega_peak == 0.0 and r.delay_independent


def test_infinite_radius_on_the_grid_is_reported_where_it_is():
    """J with eigenvalues +-j: (j w I - J) is singular at w = 1, the first grid point; rho is inf there."""
    J = np.array([[0.0, 1.0], [-1.0, 0.0]])
    assert np.array_equal(np.linalg.eigvals(J), [1j, -1j])
    r = sup_rho(J, 0.5, omega_min=1.0, omega_max=10.0, method="general")
    assert math.isinf(r.sup_rho) and r.omega_peak == 1.0 and not r.delay_independent


# ----------------------------------------------------------------------------- A1 = 0 and rank 0
@pytest.mark.parametrize("method", ["general", "auto"])
def test_zero_delayed_term_has_radius_zero(method):
    """A1 = 0: (j w I - A0)^-1 A1 = 0, rho = 0 everywhere; certified (A0 Hurwitz)."""
    A0 = np.array([[-1.0, 1.0], [0.5, -2.0]])
    r = sup_rho(A0, 1.0, A1=np.zeros((2, 2)), method=method)
    assert r.sup_rho == 0.0 and r.max_positive_omega == 0.0 and r.limit_at_zero == 0.0
    assert r.delay_independent and r.a0_hurwitz and r.sum_hurwitz


def test_beta_max_of_a_zero_delayed_term_is_every_beta():
    b = beta_max_delay_independent([[-1.0, 0.0], [0.0, -2.0]], A1=np.zeros((2, 2)))
    assert b.beta_max == math.inf and b.rho_star == 0.0 and b.omega_peak == 0.0
    assert b.plus_boundary_certified is True and b.minus_boundary_certified is True
    assert b.interval == "all real beta (rho = 0)"
    assert b.to_dict()["beta_max"] is None


# ----------------------------------------------------------------------------- beta_max with A1
def test_beta_max_of_a_scalar_with_its_own_delayed_matrix():
    """x' = -2 x + beta 0.5 x(t - tau): rho(w) = |beta| 0.5 / |j w + 2|, sup = limit |beta| / 4 at w -> 0, so
    beta_max = 4 (rho_star = 1/4).  beta = +4: A0 + beta A1 = 0, not Hurwitz (not certified); beta = -4:
    A0 + beta A1 = -4, rho < 1 for w > 0 and the limit is 1: certified.  Interval [-4, 4)."""
    b = beta_max_delay_independent([[-2.0]], A1=[[0.5]])
    assert b.beta_max == pytest.approx(4.0, rel=1e-12) and b.rho_star == pytest.approx(0.25, rel=1e-12)
    assert b.omega_peak == 0.0
    assert b.plus_boundary_certified is False and b.minus_boundary_certified is True
    assert b.interval == "[-4, 4)"


def test_beta_max_attained_at_a_positive_frequency_has_open_ends():
    """J = [[-a, b], [-b, -a]] (A1 = J): rho_star = |mu| / a at w = b > the limit 1, attained, so neither
    end is certified: (-a/|mu|, a/|mu|) open, flags False (not None)."""
    a, bb = 0.5, 2.0
    b = beta_max_delay_independent(np.array([[-a, bb], [-bb, -a]]))
    assert b.rho_star == pytest.approx(math.hypot(a, bb) / a, rel=1e-10)
    assert b.beta_max == pytest.approx(a / math.hypot(a, bb), rel=1e-10)
    assert b.omega_peak == pytest.approx(bb, rel=1e-6)
    assert b.plus_boundary_certified is False and b.minus_boundary_certified is False
    v = a / math.hypot(a, bb)
    assert b.interval == f"({-v:.6g}, {v:.6g})"


def test_beta_max_passes_n_grid_on():
    J = np.array([[-0.5, 2.0], [-2.0, -0.5]])
    with pytest.raises(Exception, match="n_grid"):
        beta_max_delay_independent(J, n_grid=7)


def test_beta_max_of_a_non_hurwitz_j():
    """Abscissa within the axis tolerance (1e-9) of 0 counts as not Hurwitz."""
    for J in ([[0.5]], [[-5e-10]], [[0.0, 1.0], [-1.0, 0.0]]):
        b = beta_max_delay_independent(J)
        assert (b.beta_max, b.rho_star, b.omega_peak) == (0.0, math.inf, 0.0)
        assert b.plus_boundary_certified is False and b.minus_boundary_certified is False
        assert b.interval == "none (J is not Hurwitz)"
    assert beta_max_delay_independent([[-2e-9]]).beta_max == 1.0  # just outside the tolerance


def test_beta_max_names_j_in_its_shape_error():
    with pytest.raises(ShapeError, match="^J must be square"):
        beta_max_delay_independent(np.ones((2, 3)))


# ----------------------------------------------------------------------------- the verdict sentences
def test_verdict_of_each_branch():
    r = sup_rho([[0.5]], 0.1)
    assert r.verdict == "not certified: A0 is not Hurwitz (necessary for stability independent of delay)"
    r = sup_rho([[-1.0]], 2.0)  # A0 + 2 A0 = -3 Hurwitz; rho -> 2 as w -> 0
    assert r.verdict.startswith("not certified: rho = ")
    r = sup_rho([[-1.0]], -1.0)  # A0 - A0 = 0: marginal at tau = 0
    assert r.sum_marginal and r.verdict == (
        "not certified: A0 + beta A1 has an eigenvalue on the imaginary axis (within the axis tolerance) "
        "or is singular, so the system is only marginal at tau = 0 (if singular, s = 0 is a root for "
        "every delay)")
    r = sup_rho([[-1.0]], -2.0)  # A0 - 2 A0 = 1: unstable at tau = 0
    assert not r.sum_marginal and r.verdict == (
        "not certified: A0 + beta A1 is not Hurwitz, so the system is unstable already at tau = 0")
    r = sup_rho([[-1.0]], 0.5)
    assert r.verdict == ("certified: rho < 1 for all w > 0 checked (sup 0.5) and A0, A0 + beta A1 Hurwitz: "
                         "stable for every tau >= 0")
    r = sup_rho([[-1.0]], 1.0)  # real eigenvalue, beta = 1: rho -> 1 only as w -> 0
    assert r.boundary and r.delay_independent
    assert r.verdict == ("certified: rho < 1 for all w > 0 checked (sup 1 (boundary: rho -> 1 only in the "
                         "limit w -> 0)) and A0, A0 + beta A1 Hurwitz: stable for every tau >= 0")


# ----------------------------------------------------------------------------- the frequency range
def test_default_range_of_a_pair_factor():
    """A1 = beta J, J = [[-2]]: the pair (lam, mu) = (-2, -2 beta), omega_max = 1.05 (|lam| + |mu|) + 1e-12,
    omega_min = 1e-6 omega_max (docstring of sup_rho)."""
    r = sup_rho([[-2.0]], 0.5)
    hi = 1.05 * (2.0 + 1.0) + 1e-12
    assert r.omega_searched[1] == pytest.approx(hi, rel=1e-15, abs=0)
    assert r.omega_searched[0] == pytest.approx(1e-6 * hi, rel=1e-15, abs=0)


@pytest.mark.parametrize("index", [1, 6])
def test_a_peak_next_to_either_end_of_the_grid_is_refined(index):
    """n_grid = 8, ratio 1.5: the grid point nearest the peak w = b of [[-a, b], [-b, -a]] (A1 = J) is
    the second / the second-to-last one; the sup is still refined to |mu| / a (1e-10)."""
    a, b = 0.4, 3.0
    J = np.array([[-a, b], [-b, -a]])
    if index == 1:
        lo = b * 1.01 / 1.5
        hi = lo * 1.5 ** 7
    else:
        hi = b * 1.01 * 1.5
        lo = hi / 1.5 ** 7
    ws = np.geomspace(lo, hi, 8)
    assert int(np.argmin(np.abs(ws - b))) == index
    r = sup_rho(J, 1.0, n_grid=8, omega_min=lo, omega_max=hi, method="general")
    assert r.omega_searched == (lo, hi)
    assert r.max_positive_omega == pytest.approx(math.hypot(a, b) / a, rel=1e-10)


def _rho_oracle(A0, A1, w):
    """rho((j w I - A0)^-1 A1) = max 1/|z| over the roots z of det(j w I - A0 - z A1) (2 x 2, det A1 != 0):
    mu is an eigenvalue iff det(A1 - mu (j w I - A0)) = 0, i.e. z = 1/mu solves det(j w I - A0 - z A1) = 0."""
    M = 1j * w * np.eye(2) - A0
    N = A1
    c2 = np.linalg.det(N)
    c1 = -(M[0, 0] * N[1, 1] + M[1, 1] * N[0, 0]) + (M[0, 1] * N[1, 0] + M[1, 0] * N[0, 1])
    c0 = np.linalg.det(M)
    return float(np.max(1.0 / np.abs(np.roots([c2, c1, c0]))))


@pytest.mark.parametrize("method", ["auto", "general"])
def test_sup_rho_with_a_non_commuting_delayed_matrix(method):
    """A0, A1 do not commute (swept with the r x r factorisation of A1): the sup and the w -> 0 limit
    rho(A0^-1 A1) against the z-polynomial on a fine grid refined by bounded Brent."""
    from scipy.optimize import minimize_scalar

    A0 = np.array([[-0.2, 3.0], [-3.0, -0.2]])
    A1 = np.array([[0.3, 0.1], [-0.2, 0.25]])
    assert not np.allclose(A0 @ A1, A1 @ A0)
    beta = 0.5
    ws = np.geomspace(1e-3, 20.0, 20001)
    vals = [_rho_oracle(A0, beta * A1, w) for w in ws]
    k = int(np.argmax(vals))
    res = minimize_scalar(lambda w: -_rho_oracle(A0, beta * A1, w), bounds=(ws[k - 1], ws[k + 1]),
                          method="bounded", options={"xatol": 1e-12})
    r = sup_rho(A0, beta, A1=A1, method=method)
    assert r.max_positive_omega == pytest.approx(-res.fun, rel=1e-9)
    assert r.omega_peak == pytest.approx(res.x, rel=1e-6)
    lim0 = float(np.max(np.abs(np.linalg.eigvals(np.linalg.solve(A0, beta * A1)))))
    assert r.limit_at_zero == pytest.approx(lim0, rel=1e-12)


def test_zero_delayed_term_in_a_clustered_block_has_radius_zero():
    """A0 with eigenvalues -1 +- 1e-4 j (one cluster: a general block, swept in a batch) and A1 = 0."""
    A0 = np.array([[-1.0, 1e-4], [-1e-4, -1.0]])
    r = sup_rho(A0, 1.0, A1=np.zeros((2, 2)))
    assert r.sup_rho == 0.0 and r.max_positive_omega == 0.0 and r.delay_independent


def test_default_beta_is_one_and_n_grid_eight_is_allowed():
    r = sup_rho([[-1.0]])
    assert r.beta == 1.0 and r.sup_rho == 1.0 and r.boundary
    assert sup_rho([[-1.0]], 0.5, n_grid=8).sup_rho == 0.5


def test_sup_rho_names_its_arguments_in_errors():
    with pytest.raises(ShapeError, match="^J must be square"):
        sup_rho(np.ones((2, 3)))
    with pytest.raises(Exception, match="beta"):
        sup_rho([[-1.0]], 1j)


def test_general_range_uses_the_block_norms():
    """method='general', A1 = beta J: omega_max = 1.05 (||J|| + |beta| ||J||) + 1e-12 with the 2-norm of the
    (non-normal) block; 'auto' uses the factor's 1.05 (|lam| + |mu|) + 1e-12 instead."""
    J = np.array([[-1.0, 5.0], [-0.1, -2.0]])
    beta = 0.5
    n = np.linalg.norm(J, 2)
    r = sup_rho(J, beta, method="general")
    assert r.omega_searched[1] == pytest.approx(1.05 * (n + beta * n) + 1e-12, rel=1e-14)
    lam = np.linalg.eigvals(J)
    r = sup_rho(J, beta, method="auto")
    hi = 1.05 * (np.max(np.abs(lam)) + beta * np.max(np.abs(lam))) + 1e-12
    assert r.omega_searched[1] == pytest.approx(hi, rel=1e-12)
    assert r.omega_searched[1] < 1.05 * (n + beta * n)


def test_given_range_is_used():
    r = sup_rho([[-1.0]], 0.5, omega_min=0.1, omega_max=5.0)
    assert r.omega_searched == (0.1, 5.0)


def test_a0_and_sum_tolerances():
    """A0 = -5e-10 is within the axis tolerance 1e-9: not Hurwitz.  A0 + A1 = -1.5e-9 with ||A0|| + ||A1|| = 2:
    within the sum's tolerance 2e-9 (scaled by both norms), marginal.  A non-normal sum
    [[-1, 1e5], [0, -1]] (eigenvalues -1) has sigma_min ~ 1e-5 <= its tolerance 1e-9 (1e5 + 1): singular,
    so not Hurwitz either (marginal)."""
    assert not sup_rho([[-5e-10]], 0.5).a0_hurwitz
    r = sup_rho([[-1.0]], 1.0, A1=[[1.0 - 1.5e-9]])
    assert r.a0_hurwitz and not r.sum_hurwitz and r.sum_marginal and not r.delay_independent
    A0 = np.array([[-2.0, 1e5], [0.0, -2.0]])
    r = sup_rho(A0, 1.0, A1=np.eye(2))
    assert r.a0_hurwitz and not r.sum_hurwitz and r.sum_marginal and not r.delay_independent


def test_verdict_of_a_finite_margin():
    r = sup_rho([[-1.0]], 2.0)
    assert r.verdict.endswith(
        " rad/s; since rho -> 0 as w -> inf, some eigenvalue has modulus 1 at a finite w, so a root reaches the "
        "imaginary axis at a finite delay (NOT stable independent of delay; see delay_margin)")


def test_to_dict_of_both_results_has_every_field():
    import json

    r = sup_rho([[-1.0]], 0.5)
    d = r.to_dict()
    assert d == {"beta": 0.5, "sup_rho": r.sup_rho, "omega_peak": r.omega_peak, "limit_at_zero": 0.5,
                 "max_positive_omega": r.max_positive_omega, "omega_searched": list(r.omega_searched),
                 "a0_hurwitz": True, "sum_hurwitz": True, "delay_independent": True, "boundary": False,
                 "verdict": r.verdict, "sum_marginal": False}
    assert d["sup_rho"] == 0.5 and d["omega_peak"] == 0.0 and isinstance(d["omega_searched"], list)
    json.dumps(d, allow_nan=False)
    b = beta_max_delay_independent([[-2.0]], A1=[[0.5]])
    d = b.to_dict()
    assert d == {"beta_max": 4.0, "rho_star": 0.25, "omega_peak": 0.0, "plus_boundary_certified": False,
                 "minus_boundary_certified": True, "interval": "[-4, 4)"}
    json.dumps(d, allow_nan=False)
