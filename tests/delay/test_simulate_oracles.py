"""delay.simulate against exact solutions: the method of steps written as one linear ODE per delay
interval and solved with scipy's expm (retarded (2.48) and distributed (2.52) equations), RK4's
fourth order, the tau = 0 path, the step rule, the divergence bound and growth_rate (issue 13:
delay.simulate's surviving mutants)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

from uavgames.delay import simulate as sim
from uavgames.delay.simulate import DDEResult, simulate_dde
from uavgames.errors import DelayError

A0 = np.array([[-0.4, 0.3], [-0.2, -0.1]])
A1 = np.array([[0.5, -0.8], [0.3, 0.2]])
X0 = np.array([1.0, -0.5])


def _method_of_steps(A0, A1, tau, x0, t, distributed):
    """x(t) exactly: on [k tau, (k+1) tau] the segments w_j(s) = x(s + j tau), j = 0..k, s in [0, tau],
    solve one linear ODE (block bidiagonal, the history x0 as a constant input).  Retarded:
    w_j' = A0 w_j + A1 w_{j-1}.  Distributed, with z = int_{t-tau}^t x: (w_j, z_j)' =
    (A0 w_j + A1 z_j, w_j - w_{j-1}), z(0) = tau x0.  Each segment starts where the previous one ended."""
    n = len(x0)
    m = 2 * n if distributed else n
    k = int(t // tau)
    s = t - k * tau
    starts = []  # the state of segment j at s = 0
    y = np.r_[x0, tau * x0] if distributed else x0.copy()
    for j in range(k + 1):
        starts.append(y)
        if j < k:
            y = _segments(A0, A1, tau, x0, starts, tau, distributed)[-m:]
    return _segments(A0, A1, tau, x0, starts, s, distributed)[-m:][:n]


def _segments(A0, A1, tau, x0, starts, s, distributed):
    n = len(x0)
    m = 2 * n if distributed else n
    J = len(starts)
    M = np.zeros((J * m + 1, J * m + 1))  # the last coordinate is the constant 1 (the history input)
    for j in range(J):
        b = slice(j * m, (j + 1) * m)
        if distributed:
            M[j * m:j * m + n, j * m:j * m + n] = A0
            M[j * m:j * m + n, j * m + n:(j + 1) * m] = A1
            M[j * m + n:(j + 1) * m, j * m:j * m + n] = np.eye(n)
            if j == 0:
                M[n:2 * n, -1] = -x0
            else:
                M[j * m + n:(j + 1) * m, (j - 1) * m:(j - 1) * m + n] = -np.eye(n)
        else:
            M[b, b] = A0
            if j == 0:
                M[b, -1] = A1 @ x0
            else:
                M[b, (j - 1) * m:j * m] = A1
    y0 = np.r_[np.concatenate(starts), 1.0]
    return (sla.expm(M * s) @ y0)[:-1]


def test_method_of_steps_oracle_against_the_scalar_closed_form():
    # x' = a x(t - 1), x = 1 before 0: x(t) = sum_k a^k (t - (k - 1))^k / k! over k <= floor(t) + 1
    a, t = -0.7, 2.6
    closed = sum(a ** k * (t - (k - 1)) ** k / np.prod(np.arange(1, k + 1)) for k in range(int(t) + 2))
    got = _method_of_steps(np.zeros((1, 1)), np.array([[a]]), 1.0, np.array([1.0]), t, False)
    assert got[0] == pytest.approx(closed, rel=1e-13)


@pytest.mark.parametrize("distributed", [False, True])
def test_rk4_with_hermite_history_matches_the_method_of_steps(distributed):
    tau, t_final = 0.8, 3.0
    res = simulate_dde(A0, A1, tau, X0, t_final, dt=0.02, distributed=distributed)
    assert not res.diverged
    assert res.t.shape == (151,) and res.x.shape == (151, 2)
    np.testing.assert_allclose(res.t, np.arange(151) * 0.02, rtol=0, atol=1e-15)
    for i in (1, 7, 40, 41, 99, 150):  # inside the first interval, at t = tau, later intervals, the end
        exact = _method_of_steps(A0, A1, tau, X0, res.t[i], distributed)
        np.testing.assert_allclose(res.x[i], exact, rtol=0, atol=1e-8)


@pytest.mark.parametrize("distributed", [False, True])
def test_error_falls_by_sixteen_when_the_step_halves(distributed):
    tau, t_final = 0.8, 2.4
    exact = _method_of_steps(A0, A1, tau, X0, t_final, distributed)
    errs = [np.max(np.abs(simulate_dde(A0, A1, tau, X0, t_final, dt=dt, distributed=distributed).x[-1] - exact))
            for dt in (0.1, 0.05, 0.025)]
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all((ratios > 12) & (ratios < 20)), (errs, ratios)  # fourth order: 2^4 = 16


@pytest.mark.parametrize("distributed", [False, True])
def test_a_delay_off_the_step_grid_is_interpolated(distributed):
    tau = 0.73  # dt = 0.02 does not divide it: the delayed values come from the Hermite interpolant
    res = simulate_dde(A0, A1, tau, X0, 2.0, dt=0.02, distributed=distributed)
    exact = _method_of_steps(A0, A1, tau, X0, 2.0, distributed)
    np.testing.assert_allclose(res.x[-1], exact, rtol=0, atol=5e-6)


@pytest.mark.parametrize("distributed", [False, True])
def test_zero_delay_is_the_ode_of_its_limit(distributed):
    # tau = 0: x' = (A0 + A1) x (retarded), x' = A0 x (distributed: the integral over an empty window)
    res = simulate_dde(A0, A1, 0.0, X0, 2.0, dt=0.05, distributed=distributed)
    A = A0 if distributed else A0 + A1
    assert not res.diverged and res.x.shape == (41, 2)
    np.testing.assert_allclose(res.t, np.linspace(0, 2.0, 41), rtol=0, atol=1e-15)
    np.testing.assert_allclose(res.x[-1], sla.expm(2.0 * A) @ X0, rtol=0, atol=1e-7)
    np.testing.assert_array_equal(res.x[0], X0)


def test_step_rule():
    # dt = 0.3 over 1 s: ceil(1 / 0.3) = 4 steps of 0.25; tau = 0.2 caps the step at tau / 2 = 0.1
    assert np.diff(simulate_dde(A0, A1, 0.0, X0, 1.0, dt=0.3).t) == pytest.approx([0.25] * 4, abs=1e-15)
    assert np.diff(simulate_dde(A0, A1, 0.2, X0, 1.0, dt=0.3).t) == pytest.approx([0.1] * 10, abs=1e-15)
    # t_final / dt an integer up to rounding: no extra step
    assert simulate_dde(A0, A1, 0.5, X0, 0.3, dt=0.1).t.shape == (4,)
    assert simulate_dde(A0, A1, 0.5, X0, 0.05, dt=0.1).t.shape == (2,)  # one step, shortened to t_final


def test_step_budget(monkeypatch):
    monkeypatch.setattr(sim, "MAX_STEPS", 100)
    assert simulate_dde(A0, A1, 0.0, X0, 1.0, dt=0.01).t.shape == (101,)  # exactly the budget
    with pytest.raises(DelayError, match="exceed 100"):
        simulate_dde(A0, A1, 0.0, X0, 1.0, dt=0.0099)


@pytest.mark.parametrize("distributed", [False, True])
def test_divergence_stops_at_the_first_state_beyond_the_bound(distributed):
    A0u, A1u = np.array([[0.5]]), np.array([[1.0]])
    res = simulate_dde(A0u, A1u, 0.5, [1.0], 50.0, dt=0.01, distributed=distributed, bound=10.0)
    assert res.diverged
    assert abs(res.x[-1, 0]) > 10.0 and np.all(np.abs(res.x[:-1, 0]) <= 10.0)
    assert res.t.shape == res.x.shape[:1]
    np.testing.assert_allclose(res.t, np.arange(res.t.size) * 0.01, rtol=0, atol=1e-12)
    full = simulate_dde(A0u, A1u, 0.5, [1.0], 50.0, dt=0.01, distributed=distributed)  # bound 1e12
    assert full.diverged and full.t.size > res.t.size
    np.testing.assert_array_equal(res.x, full.x[:res.x.shape[0]])  # the same trajectory, cut


def test_growth_rate_is_the_slope_of_log_norm():
    t = np.linspace(0.0, 10.0, 101)
    x = np.stack([3.0 * np.exp(-0.4 * t), 4.0 * np.exp(-0.4 * t)], axis=1)  # |x| = 5 exp(-0.4 t)
    r = DDEResult(t, x, False)
    assert r.growth_rate() == pytest.approx(-0.4, abs=1e-12)
    # only t >= t_from counts: a different slope before 5 s does not change it
    x2 = x.copy()
    x2[t < 5.0] *= np.exp(0.3 * (5.0 - t[t < 5.0]))[:, None] ** 3
    assert DDEResult(t, x2, False).growth_rate() == pytest.approx(-0.4, abs=1e-12)
    assert DDEResult(t, x2, False).growth_rate(t_from=0.0) != pytest.approx(-0.4, abs=1e-3)
    assert DDEResult(t, x2, False).growth_rate(t_from=6.0) == pytest.approx(-0.4, abs=1e-12)
    # zero states are left out; fewer than two non-zero samples give -inf
    x3 = x.copy()
    x3[60:70] = 0.0
    assert DDEResult(t, x3, False).growth_rate() == pytest.approx(-0.4, abs=1e-12)
    x4 = np.zeros_like(x)
    x4[-1] = 1.0
    assert DDEResult(t, x4, False).growth_rate() == float("-inf")
    x4[-2] = 1.0
    assert DDEResult(t, x4, False).growth_rate() == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("a", [-0.2, 0.5])
def test_simulated_growth_rate_is_the_rightmost_root(a):
    # x' = a x(t - 1) with a > -1/e: the rightmost root of s = a e^{-s} is real, s = W_0(a); the other roots
    # lie far to the left, so log |x| has that slope once they have decayed
    from scipy.special import lambertw
    res = simulate_dde([[0.0]], [[a]], 1.0, [1.0], 40.0, dt=0.01)
    assert not res.diverged
    assert res.growth_rate(t_from=20.0) == pytest.approx(float(lambertw(a).real), abs=1e-6)
