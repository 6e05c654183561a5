"""The fixed-step integrators against closed forms (mutation gaps of sim/integrate, docs/mutation.md).

For x' = A x one classical RK4 step is exactly the degree-4 Taylor polynomial of exp(h A), and one
forward-Euler step is I + h A; both are evaluated here from the series, not through the module.
"""

import math

import numpy as np
import pytest

from uavgames.errors import RateError
from uavgames.sim.integrate import INTEGRATORS, euler_step, rk4_step, whole_multiple


def _taylor(A, h, order):
    out, term = np.eye(A.shape[0]), np.eye(A.shape[0])
    for k in range(1, order + 1):
        term = term @ (h * A) / k
        out = out + term
    return out


@pytest.mark.parametrize("h", [0.1, 0.7, -0.3])
def test_rk4_step_is_degree_4_taylor_polynomial_of_exp(h):
    A = np.array([[0.3, -1.2, 0.0], [0.8, -0.5, 0.4], [0.1, 0.2, -0.9]])
    x = np.array([1.0, -2.0, 0.5])
    np.testing.assert_allclose(rk4_step(lambda v: v @ A.T, x, h), _taylor(A, h, 4) @ x, rtol=1e-13, atol=1e-14)


def test_rk4_scalar_growth_and_stage_weights():
    """x' = x, h = 1: 1 + 1 + 1/2 + 1/6 + 1/24; x' = t-free quartic-free f checks each stage weight."""
    assert rk4_step(lambda v: v, np.array(1.0), 1.0) == pytest.approx(1 + 1 + 0.5 + 1 / 6 + 1 / 24, rel=1e-15)
    # non-autonomous in disguise: the state (t, y) with t' = 1, y' = t^3; RK4 is exact for quartics
    f = lambda v: np.array([1.0, v[0] ** 3])  # noqa: E731
    out = rk4_step(f, np.array([0.5, 2.0]), 0.8)
    assert out[0] == pytest.approx(1.3, rel=1e-15)
    assert out[1] == pytest.approx(2.0 + (1.3**4 - 0.5**4) / 4, rel=1e-14)


def test_rk4_keeps_batch_axes():
    A = np.array([[0.0, 1.0], [-4.0, -0.2]])
    X = np.array([[1.0, 0.0], [0.0, 1.0], [2.0, -1.0]])
    out = rk4_step(lambda v: v @ A.T, X, 0.05)
    np.testing.assert_allclose(out, X @ _taylor(A, 0.05, 4).T, rtol=1e-14, atol=1e-15)


def test_euler_step_is_first_order_polynomial():
    A = np.array([[0.3, -1.2], [0.8, -0.5]])
    x = np.array([1.0, -2.0])
    np.testing.assert_allclose(euler_step(lambda v: A @ v, x, 0.2), x + 0.2 * (A @ x), rtol=1e-15)
    assert euler_step(lambda v: -v, np.array(2.0), 0.25) == pytest.approx(1.5, rel=1e-15)


def test_integrator_table():
    assert INTEGRATORS["rk4"] is rk4_step
    assert INTEGRATORS["euler"] is euler_step


@pytest.mark.parametrize(("period", "base", "n"), [(0.01, 0.001, 10), (0.002, 0.002, 1), (0.3, 0.1, 3),
                                                   (1.0, 1e-4, 10000)])
def test_whole_multiple_returns_the_integer_ratio(period, base, n):
    out = whole_multiple(period, base, "control_dt", "dt")
    assert out == n and isinstance(out, int)


@pytest.mark.parametrize(("period", "base"), [(0.0105, 0.001), (0.0005, 0.001), (0.0, 0.001),
                                              (1.0 + 1e-6, 0.5), (0.001 * (1 - 2e-9), 0.001)])
def test_whole_multiple_rejects_non_multiples_and_zero(period, base):
    with pytest.raises(RateError, match="whole multiple"):
        whole_multiple(period, base, "control_dt", "dt")


def test_whole_multiple_tolerance_is_relative_to_the_ratio():
    """|ratio - n| <= 1e-9 max(1, ratio): a float-rounding error passes, a 1e-8 relative one does not."""
    assert whole_multiple(0.1 * 3, 0.1, "a", "b") == 3  # 0.30000000000000004 / 0.1
    big = 1e6
    assert whole_multiple(big * 1e-3 * (1 + 5e-10), 1e-3, "a", "b") == 1_000_000
    with pytest.raises(RateError):
        whole_multiple(big * 1e-3 * (1 + 5e-9), 1e-3, "a", "b")
    assert math.isclose(0.3 / 0.1, 3, rel_tol=1e-12)
