"""delay.simulate: what its inputs are checked for, the defaults, the divergence stop and the
growth-rate window, each against a hand-computed value (issue 13: the survivors of the mutation run
of simulate.py against test_simulate_oracles.py)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

from uavgames.delay.simulate import DDEResult, simulate_dde
from uavgames.errors import NotFiniteError, ParameterError, ShapeError

A0 = np.array([[-0.4, 0.3], [-0.2, -0.1]])
A1 = np.array([[0.5, -0.8], [0.3, 0.2]])
X0 = np.array([1.0, -0.5])


def _slope(t, y):
    """Least-squares slope of y over t, by the normal equations."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    return float(((t - t.mean()) * (y - y.mean())).sum() / ((t - t.mean()) ** 2).sum())


def _result(t, norms):
    return DDEResult(np.asarray(t, float), np.c_[np.asarray(norms, float), np.zeros(len(norms))], False)


def test_growth_rate_default_window_is_the_second_half_of_the_horizon():
    # t = 0..3: the second half is t >= 1.5, i.e. {2, 3}; log|x| is not a line, so any other window differs
    norms = np.exp([0.0, 5.0, 1.0, 4.0])
    r = _result([0, 1, 2, 3], norms)
    assert r.growth_rate() == pytest.approx(_slope([2, 3], [1.0, 4.0]), rel=1e-12)
    assert r.growth_rate() == pytest.approx(3.0, rel=1e-12)


def test_growth_rate_window_includes_its_start():
    norms = np.exp([0.0, 0.0, 2.0, 1.0, 5.0])
    r = _result([0, 1, 2, 3, 4], norms)
    assert r.growth_rate(t_from=2.0) == pytest.approx(_slope([2, 3, 4], [2.0, 1.0, 5.0]), rel=1e-12)
    assert r.growth_rate(t_from=2.0) == pytest.approx(1.5, rel=1e-12)


def test_growth_rate_of_fewer_than_two_nonzero_states_is_minus_infinity():
    r = _result([0, 1, 2, 3], [1.0, 0.0, 0.0, 2.0])
    assert r.growth_rate() == float("-inf")


def test_default_step_is_a_hundredth_of_a_second():
    r = simulate_dde(A0, A1, 1.0, X0, 1.0)  # tau / 2 = 0.5 does not bind
    assert np.diff(r.t) == pytest.approx(np.full(100, 0.01), rel=1e-12)


@pytest.mark.parametrize("tau", [0.0, 0.3])
def test_a_run_that_stays_bounded_says_it_did_not_diverge(tau):
    r = simulate_dde(A0, A1, tau, X0, 0.5, dt=0.05)
    assert r.diverged is False


@pytest.mark.parametrize("A0_, A1_, name", [
    (np.ones((2, 3)), A1, "A0"),        # not square
    (A0, np.ones((3, 3)), "A1"),        # does not match A0
    (A0, np.ones((2, 3)), "A1"),
    (np.ones(2), A1, "A0"),             # 1-D
])
def test_matrices_of_the_wrong_shape_are_named(A0_, A1_, name):
    with pytest.raises(ShapeError) as e:
        simulate_dde(A0_, A1_, 0.5, X0, 1.0)
    assert str(e.value).startswith(name + " must")


@pytest.mark.parametrize("field", ["t_final", "dt"])
@pytest.mark.parametrize("bad", [0.0, -0.1, np.inf, np.nan])
def test_times_must_be_positive_and_finite(field, bad):
    kw = {"t_final": 1.0, "dt": 0.01, field: bad}
    with pytest.raises(ParameterError) as e:
        simulate_dde(A0, A1, 0.5, X0, **kw)
    assert str(e.value).startswith(field + " must")


@pytest.mark.parametrize("bad", [0.0, -1.0, np.nan])
def test_bound_must_be_positive(bad):
    with pytest.raises(ParameterError, match="bound"):
        simulate_dde(A0, A1, 0.5, X0, 1.0, bound=bad)


@pytest.mark.parametrize("x0, err", [
    ([1.0, 2.0, 3.0], ShapeError), ([[1.0, 2.0]], ShapeError), ([1.0 + 1j, 0.0], ShapeError),
    (["a", "b"], ShapeError), ([np.nan, 0.0], NotFiniteError),
])
def test_bad_initial_states_are_named(x0, err):
    with pytest.raises(err) as e:
        simulate_dde(A0, A1, 0.5, x0, 1.0)
    assert str(e.value).startswith("x0 ")


def test_a_bound_below_one_is_a_bound():
    z = np.zeros((1, 1))
    assert not simulate_dde(z, z, 0.5, [0.25], 1.0, dt=0.25, bound=0.5).diverged
    r = simulate_dde(z, [[1.0]], 0.5, [0.25], 1.0, dt=0.25, bound=0.5)  # x = 0.25 (1 + t) reaches 0.5 at t = 1
    assert r.diverged and r.t[-1] == 1.0 and r.x[-1, 0] > 0.5 and np.all(r.x[:-1, 0] <= 0.5)


def test_a_state_equal_to_the_bound_does_not_exceed_it():
    z = np.zeros((1, 1))
    r = simulate_dde(z, z, 0.5, [5.0], 1.0, dt=0.25, bound=5.0)  # x(t) = 5 exactly
    assert not r.diverged and len(r.t) == 5 and np.all(r.x == 5.0)


def test_without_a_bound_the_run_stops_at_the_first_non_finite_state():
    # x' = 1e300 x(t - tau) overflows in a few steps; with bound = inf only the finiteness check stops it
    r = simulate_dde([[0.0]], [[1e300]], 0.5, [1.0], 10.0, dt=0.25, bound=np.inf)
    assert r.diverged
    assert not np.isfinite(r.x[-1, 0])
    assert np.all(np.isfinite(r.x[:-1]))
    assert len(r.t) < 41


def test_a_step_longer_than_one_second_matches_the_exact_solution():
    # h = 2 s, tau = 4 s on the step grid, slow dynamics: RK4's error is ~2e-10 here (1.2e-11 at h = 1,
    # 7e-13 at h = 0.5: the h^4 ratio of 16).  Exact solution on [0, tau]: x' = a x + b x0 (constant
    # history); on [tau, 2 tau] the method of steps with w0(s) = x(s), w1(s) = x(s + tau):
    # w1' = a w1 + b w0, w0' = a w0 + b x0.
    a, b, tau, x0 = -0.01, -0.005, 4.0, 1.0
    r = simulate_dde([[a]], [[b]], tau, [x0], 2 * tau, dt=2.0)
    assert np.diff(r.t) == pytest.approx(np.full(4, 2.0))
    M = np.array([[a, b * x0], [0.0, 0.0]])
    x_tau = (sla.expm(M * tau) @ [x0, 1.0])[0]
    M2 = np.array([[a, b, 0.0], [0.0, a, b * x0], [0.0, 0.0, 0.0]])
    x_2tau = (sla.expm(M2 * tau) @ [x_tau, x0, 1.0])[0]
    assert r.x[-1, 0] == pytest.approx(x_2tau, rel=1e-8)


@pytest.mark.parametrize("distributed", [False, True])
def test_without_delay_the_bound_stops_the_run_too(distributed):
    # tau = 0: x' = (A0 + A1) x = 2 x (retarded) or A0 x = x (distributed); RK4's growth per step of
    # h = 0.1 is the Taylor polynomial of e^{a h}, so the first state beyond 100 is known in closed form
    a = 1.0 if distributed else 2.0
    g = sum((a * 0.1) ** j / np.prod(np.arange(1, j + 1)) for j in range(5))
    first = int(np.ceil(np.log(100.0) / np.log(g)))
    r = simulate_dde([[1.0]], [[1.0]], 0.0, [1.0], 10.0, dt=0.1, distributed=distributed, bound=100.0)
    assert r.diverged
    assert len(r.t) == first + 1
    assert r.x[-1, 0] == pytest.approx(g ** first, rel=1e-12) and r.x[-2, 0] <= 100.0


def test_without_delay_an_overflow_to_nan_stops_the_run_without_a_warning():
    # one RK4 step of h = 1: k2 overflows to inf, k3 = (-inf, inf), k4 = A @ (x + k3) has inf - inf = NaN;
    # the stop handles it, no RuntimeWarning (the suite turns those into errors)
    A = np.array([[1e200, -1e200], [1e200, 1e200]])
    r = simulate_dde(A, np.zeros((2, 2)), 0.0, [1.0, 0.0], 5.0, dt=1.0, bound=np.inf)
    assert r.diverged and len(r.t) == 2 and np.isnan(r.x[-1]).any()


def test_without_delay_and_without_a_bound_overflow_stops_the_run():
    r = simulate_dde([[1e100]], [[0.0]], 0.0, [1.0], 10.0, dt=1.0, bound=np.inf)  # one RK4 step: inf
    assert r.diverged and not np.isfinite(r.x[-1, 0]) and np.all(np.isfinite(r.x[:-1]))
