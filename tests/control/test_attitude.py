"""Inner loop (2.14)-(2.20)."""

import numpy as np
import pytest

from uavgames.control.attitude import MIXER, AttitudePID, AttitudeState, attitude_control, hover_delta, wrap_angle
from uavgames.models.layout import EULER, N_STATE, OMEGA
from uavgames.models.quadrotor import QuadrotorParams, dynamics, rotor_wrench
from uavgames.sim.integrate import rk4_step

P = QuadrotorParams()
PID = AttitudePID()


def test_zero_error_gives_hover_rotor_speeds_and_weight():
    rotor, _, rates = attitude_control(AttitudeState.zeros(), np.zeros(3), np.zeros(3), np.zeros(3), 0.0, P, PID, 0.002)
    np.testing.assert_allclose(rotor, P.omega_hover, rtol=1e-15)
    mu, tau = rotor_wrench(P, rotor)
    assert mu == pytest.approx(P.mass * P.g, rel=1e-14)
    np.testing.assert_allclose(tau, 0, atol=1e-18)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_positive_angle_error_gives_positive_torque_on_that_axis(axis):
    eta_des = np.zeros(3)
    eta_des[axis] = 0.05
    rotor, _, _ = attitude_control(AttitudeState.zeros(), np.zeros(3), np.zeros(3), eta_des, 0.0, P, PID, 0.002)
    _, tau = rotor_wrench(P, rotor)
    assert tau[axis] > 0
    if axis == 2:
        np.testing.assert_allclose(tau[:2], 0, atol=1e-12)
    else:
        # the linear mixer (2.16) through the quadratic rotor law (2.19) leaks
        # a yaw torque -2 d dW^2 from a roll or pitch command (docs/seed-notes.md)
        dW = (rotor[3] - rotor[1]) / 2 if axis == 0 else (rotor[2] - rotor[0]) / 2
        assert tau[1 - axis] == pytest.approx(0.0, abs=1e-12)
        sign = -1.0 if axis == 0 else 1.0  # roll raises W2^2 + W4^2, pitch W1^2 + W3^2
        assert tau[2] == pytest.approx(sign * 2 * P.d_drag * dW**2, rel=1e-9)


def test_delta_omega_net_is_first_order_thrust_correction():
    """(2.18) linearises k sum(W^2): thrust = m g + m w_d' + 4 k dW^2 exactly."""
    for wdot in (-2.0, 0.5, 3.0):
        dW = hover_delta(P, wdot)
        mu, _ = rotor_wrench(P, np.full(4, P.omega_hover + dW))
        assert mu == pytest.approx(P.weight + P.mass * wdot + 4 * P.k_thrust * dW**2, rel=1e-12)


def test_mixer_is_2_16():
    np.testing.assert_array_equal(MIXER, [[1, 0, -1, 1], [1, -1, 0, -1], [1, 0, 1, 1], [1, 1, 0, -1]])


def test_wrap_angle():
    np.testing.assert_allclose(wrap_angle(np.array([0.0, 3 * np.pi / 2, -3 * np.pi / 2, np.pi])),
                               [0.0, -np.pi / 2, np.pi / 2, np.pi])


def test_closed_inner_loop_tracks_held_attitude_command():
    """The Table 1 PID with the assumed inertia settles on a held command (integral action)."""
    x = np.zeros(N_STATE)
    eta_des = np.array([0.1, -0.08, 0.3])
    state = AttitudeState.zeros()
    T = 0.002
    yaw_err = []
    for k in range(int(30 / T)):
        rotor, state, _ = attitude_control(state, x[EULER], x[OMEGA], eta_des, 0.0, P, PID, T)
        mu, tau = rotor_wrench(P, rotor)
        x = rk4_step(lambda xx: dynamics(xx, mu, tau, P), x, T)
        if k % 2500 == 0:
            yaw_err.append(abs(x[EULER][2] - eta_des[2]))
    np.testing.assert_allclose(x[EULER][:2], eta_des[:2], atol=1e-5)
    # yaw: the small integral gain (I = 0.11) removes the yaw-torque leak of the
    # mixer slowly; the error is small and still shrinking at 30 s
    assert yaw_err[-1] < 1e-2
    assert all(b < a for a, b in zip(yaw_err[3:], yaw_err[4:]))
    np.testing.assert_allclose(x[OMEGA], 0, atol=1e-3)


def test_pid_gain_validation():
    with pytest.raises(ValueError, match="P"):
        AttitudePID(P=(1.0, 1.0))
    with pytest.raises(ValueError, match=">= 0"):
        AttitudePID(D=(1.0, -1.0, 1.0))
