"""Backstepping law (2.22)/(2.30), error matrix (2.33), Lyapunov function (2.28)."""

import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from uavgames.control.backstepping import (
    BacksteppingGains,
    desired_force,
    desired_force_lyapunov_form,
    error_matrix,
    lyapunov_rate_ideal,
    lyapunov_value,
)
from uavgames.control.trajectory import Hover, SeedPath
from uavgames.errors import NotPositiveDefiniteError, ShapeError
from uavgames.models.layout import N_STATE, POS, VEL
from uavgames.models.quadrotor import QuadrotorParams
from uavgames.sim.quadsim import OffsetReference, SimConfig, simulate
from uavgames.control.attitude import AttitudePID

P = QuadrotorParams()
gain = st.floats(0.05, 20)


def test_seed_gains_make_J_hurwitz_with_expected_roots():
    g = BacksteppingGains()
    eig = np.linalg.eigvals(error_matrix(g))
    assert np.max(eig.real) < 0
    # independent: per axis s^2 + (k1 + k2) s + (1 + k1 k2); x/y: s^2 + 3.5 s + 4
    roots = np.concatenate([np.roots([1, 3.5, 4.0])] * 2 + [np.roots([1, 6.0, 10.0])])
    np.testing.assert_allclose(np.sort_complex(eig), np.sort_complex(roots), atol=1e-12)


@settings(max_examples=100, deadline=None)
@given(st.tuples(gain, gain, gain), st.tuples(gain, gain, gain))
def test_J_hurwitz_for_any_positive_diagonal_gains(k1, k2):
    assert np.max(np.linalg.eigvals(error_matrix(BacksteppingGains(K1=k1, K2=k2))).real) < 0


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(-5, 5), min_size=9, max_size=9), st.tuples(gain, gain, gain), st.tuples(gain, gain, gain))
def test_expanded_law_equals_lyapunov_form(v, k1, k2):
    g = BacksteppingGains(K1=k1, K2=k2)
    v = np.asarray(v)
    a = desired_force(v[:3], v[3:6], v[6:], g, P)
    b = desired_force_lyapunov_form(v[:3], v[3:6], v[6:], g, P)
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * (1 + np.abs(a).max()))


def test_lyapunov_rate_formula_matches_derivative_of_V_along_J():
    """Along x' = J x (the F = F_d case), dV/dt equals (2.32)."""
    g = BacksteppingGains()
    J = error_matrix(g)
    rng = np.random.default_rng(0)
    for _ in range(20):
        x = rng.normal(size=6)
        h = 1e-6
        xp, xm = x + h * (J @ x), x - h * (J @ x)
        dV = (lyapunov_value(xp[:3], xp[3:], g) - lyapunov_value(xm[:3], xm[3:], g)) / (2 * h)
        assert dV == pytest.approx(lyapunov_rate_ideal(x[:3], x[3:], g), rel=1e-6, abs=1e-9)
        assert lyapunov_rate_ideal(x[:3], x[3:], g) < 0


def _ideal_run(traj, x0_pos, t_final=12.0, dt=1e-3):
    x0 = np.zeros((1, N_STATE))
    x0[0, POS] = x0_pos
    cfg = SimConfig(t_final=t_final, dt=dt, control_dt=dt, inner_loop="ideal")
    return simulate(P, BacksteppingGains(), AttitudePID(), OffsetReference(traj, np.zeros((1, 3))), x0, cfg)


def test_ideal_inner_loop_error_follows_expm_J():
    """With F = F_d and a fixed set point the error obeys x' = J x (2.33):
    compare the simulated error with expm(J t) x(0) (zero-order-hold error O(dt))."""
    res = _ideal_run(Hover((0.0, 0.0, 1.0)), (0.5, -0.3, 0.7), t_final=6.0)
    J = error_matrix(BacksteppingGains())
    e0 = np.concatenate([res.position_error[0, 0], res.vel_ref[0, 0] - res.states[0, 0, VEL]])
    for k in (500, 2000, 6000):
        pred = scipy.linalg.expm(J * res.t[k]) @ e0
        got = np.concatenate([res.position_error[k, 0], res.vel_ref[k, 0] - res.states[k, 0, VEL]])
        np.testing.assert_allclose(got, pred, atol=5e-3 * np.abs(e0).max())


def test_lyapunov_function_decreases_along_ideal_trajectory():
    """Theorem 1 under Assumption 1: V (2.28) decreases on a moving (circle) reference."""
    traj = SeedPath(shape="circle", ramp_start=0.5, track_start=1.0)
    res = _ideal_run(traj, (0.6, -0.4, 0.5), t_final=25.0, dt=2e-3)
    g = BacksteppingGains()
    e_p = res.position_error[:, 0]
    e_v = res.vel_ref[:, 0] - res.states[:, 0, VEL]
    V = lyapunov_value(e_p, e_v, g)
    t = res.t[:-1]
    smooth = np.min(np.abs(t[:, None] - np.array([0.5, 1.0, traj.t_end])[None]), axis=1) > 4e-3
    live = V[:-1] > 1e-6 * V[0]  # below that, dV is round-off (~1e-17)
    dV = np.diff(V)
    assert np.all(dV[smooth & live] < 0)
    assert V[-1] < 1e-3 * V[0]


def test_gain_validation():
    with pytest.raises(NotPositiveDefiniteError, match="K1"):
        BacksteppingGains(K1=(1.0, -1.0, 1.0))
    with pytest.raises(ShapeError, match="K2"):
        BacksteppingGains(K2=(1.0, 1.0))
    with pytest.raises(ShapeError, match="diagonal"):
        BacksteppingGains(K1=[[1, 1, 0], [0, 1, 0], [0, 0, 1]])
