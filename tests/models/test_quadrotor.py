"""Rigid-body model (2.1)-(2.6), rotor wrench (2.19)-(2.20): checked against
physics (free fall, angular-momentum conservation) and an independent
rotation implementation, not against the seed's wording."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uavgames.errors import NotFiniteError, ShapeError
from uavgames.models.layout import EULER, N_STATE, OMEGA, POS, VEL
from uavgames.models.quadrotor import (
    QuadrotorParams,
    body_rates_from_euler_rates,
    check_state,
    dynamics,
    euler_rates_from_body_rates,
    rotor_wrench,
    thrust_direction,
)
from uavgames.models.rotations import euler_to_rotation
from uavgames.sim.integrate import rk4_step

P = QuadrotorParams()
angle = st.floats(-1.4, 1.4)


def test_seed_constants_and_hover_speed():
    assert (P.mass, P.arm, P.k_thrust, P.d_drag) == (0.467, 0.1785, 8e-6, 2e-7)
    # (2.17): 4 k Omega_h^2 = m g
    assert 4 * P.k_thrust * P.omega_hover**2 == pytest.approx(P.mass * P.g, rel=1e-14)
    assert P.omega_hover == pytest.approx(np.sqrt(0.467 * 9.81 / (4 * 8e-6)), rel=1e-15)


def test_hover_thrust_equals_weight_and_rest_is_equilibrium():
    mu, tau = rotor_wrench(P, np.full(4, P.omega_hover))
    assert mu == pytest.approx(P.mass * P.g, rel=1e-14)
    np.testing.assert_allclose(tau, 0.0, atol=1e-18)
    x = np.zeros(N_STATE)
    x[POS] = (1.0, -2.0, 3.0)
    np.testing.assert_allclose(dynamics(x, mu, tau, P), 0.0, atol=1e-14)


def test_torque_signs_follow_2_19():
    w = np.full(4, 400.0)
    for idx, axis, sign in [(3, 0, +1), (1, 0, -1), (2, 1, +1), (0, 1, -1)]:
        ww = w.copy()
        ww[idx] += 10
        _, tau = rotor_wrench(P, ww)
        assert np.sign(tau[axis]) == sign
    _, tau = rotor_wrench(P, np.array([410.0, 400.0, 410.0, 400.0]))
    assert tau[2] > 0  # d(W1^2 + W3^2 - W2^2 - W4^2)


@settings(max_examples=50, deadline=None)
@given(angle, angle, st.floats(-3.1, 3.1))
def test_thrust_direction_is_third_column_of_body_to_earth(phi, theta, psi):
    eta = np.array([phi, theta, psi])
    np.testing.assert_allclose(thrust_direction(eta), euler_to_rotation(eta)[:, 2], atol=1e-14)


@settings(max_examples=50, deadline=None)
@given(angle, angle, st.floats(-3.1, 3.1), st.floats(-5, 5), st.floats(-5, 5), st.floats(-5, 5))
def test_euler_rate_maps_are_inverse(phi, theta, psi, p, q, r):
    eta, w = np.array([phi, theta, psi]), np.array([p, q, r])
    np.testing.assert_allclose(body_rates_from_euler_rates(eta, euler_rates_from_body_rates(eta, w)), w,
                               atol=1e-9 * (1 + np.abs(w).max()) / np.cos(theta) ** 2)


def test_euler_kinematics_match_rotation_derivative():
    """R_EB' = R_EB S(w_B): finite difference of euler_to_rotation along eta' = W^-1 w."""
    eta = np.array([0.3, -0.4, 1.1])
    w = np.array([0.7, -0.2, 0.5])
    h = 1e-6
    deta = euler_rates_from_body_rates(eta, w)
    dR = (euler_to_rotation(eta + h * deta) - euler_to_rotation(eta - h * deta)) / (2 * h)
    S = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    np.testing.assert_allclose(dR, euler_to_rotation(eta) @ S, atol=1e-8)


def test_free_fall_is_exact_parabola():
    x = np.zeros(N_STATE)
    x[POS] = (0, 0, 10.0)
    x[VEL] = (1.0, 0, 0)
    f = lambda xx: dynamics(xx, 0.0, np.zeros(3), P)  # noqa: E731
    for _ in range(100):
        x = rk4_step(f, x, 0.01)
    np.testing.assert_allclose(x[POS], (1.0, 0.0, 10.0 - 0.5 * P.g * 1.0), atol=1e-12)


def _angular_momentum_earth(x):
    return euler_to_rotation(x[EULER]) @ (np.asarray(P.inertia) * x[OMEGA])


def test_torque_free_rotation_conserves_angular_momentum_and_energy():
    """Euler's equation I w' = -w x I w: H in the Earth frame is constant.  The
    opposite sign of the gyroscopic term (a literal reading of 2.2 with
    S(w) v = w x v) conserves energy too, but not H."""
    x = np.zeros(N_STATE)
    x[EULER] = (0.1, 0.2, 0.3)
    x[OMEGA] = (1.0, 0.5, -2.0)
    h0 = _angular_momentum_earth(x)
    e0 = 0.5 * np.sum(np.asarray(P.inertia) * x[OMEGA] ** 2)
    f = lambda xx: dynamics(xx, 0.0, np.zeros(3), P)  # noqa: E731
    for _ in range(2000):
        x = rk4_step(f, x, 5e-4)
    np.testing.assert_allclose(_angular_momentum_earth(x), h0, rtol=1e-8, atol=1e-12)
    assert 0.5 * np.sum(np.asarray(P.inertia) * x[OMEGA] ** 2) == pytest.approx(e0, rel=1e-9)
    # the flipped sign really is distinguishable
    def flipped(xx):
        d = dynamics(xx, 0.0, np.zeros(3), P)
        w = xx[OMEGA]
        I = np.asarray(P.inertia)
        d[OMEGA] = np.cross(w, I * w) / I
        return d
    y = np.zeros(N_STATE)
    y[EULER] = (0.1, 0.2, 0.3)
    y[OMEGA] = (1.0, 0.5, -2.0)
    for _ in range(2000):
        y = rk4_step(flipped, y, 5e-4)
    assert np.linalg.norm(_angular_momentum_earth(y) - h0) > 1e-4


def test_rk4_is_fourth_order_on_the_full_model():
    x0 = np.zeros(N_STATE)
    x0[EULER] = (0.2, -0.1, 0.4)
    x0[OMEGA] = (0.5, -0.3, 0.8)
    tau = np.array([1e-3, -2e-3, 5e-4])
    f = lambda xx: dynamics(xx, 5.0, tau, P)  # noqa: E731

    def run(dt):
        x = x0.copy()
        for _ in range(int(round(1.0 / dt))):
            x = rk4_step(f, x, dt)
        return x

    ref = run(1e-3)
    e1 = np.linalg.norm(run(0.04) - ref)
    e2 = np.linalg.norm(run(0.02) - ref)
    assert 12 < e1 / e2 < 20  # ratio 16 for a 4th-order method


def test_params_validation():
    with pytest.raises(ValueError, match="mass"):
        QuadrotorParams(mass=-1)
    with pytest.raises(ShapeError, match="inertia"):
        QuadrotorParams(inertia=(1e-3, 1e-3))
    with pytest.raises(ShapeError, match="last dimension 12"):
        check_state(np.zeros(11))
    bad = np.zeros(N_STATE)
    bad[3] = np.nan
    with pytest.raises(NotFiniteError):
        check_state(bad)


def test_inlined_dynamics_equal_the_composed_equations():
    """dynamics() inlines (2.6) and the inverse of (2.1) for speed; pin it to the
    named functions."""
    rng = np.random.default_rng(3)
    x = rng.normal(size=(20, N_STATE))
    mu = rng.uniform(1, 10, 20)
    tau = rng.normal(scale=1e-2, size=(20, 3))
    d = dynamics(x, mu, tau, P)
    np.testing.assert_allclose(d[:, VEL], (mu / P.mass)[:, None] * thrust_direction(x[:, EULER]) - [0, 0, P.g],
                               rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(d[:, EULER], euler_rates_from_body_rates(x[:, EULER], x[:, OMEGA]), rtol=1e-13)
    I = np.asarray(P.inertia)
    w = x[:, OMEGA]
    np.testing.assert_allclose(d[:, OMEGA], (tau - np.cross(w, I * w)) / I, rtol=1e-12, atol=1e-14)
