"""(2.14) on a *moving* attitude command: the body-rate command is the body angular velocity of the
commanded frame, checked against a finite difference of the rotation matrix, not against W(eta).

For the body-to-Earth matrix ``R(t) = R_EB(eta_d(t))`` the body rates satisfy ``[w]_x = R^T dR/dt``
(``dR/dt = R [w]_x``); the reference below takes ``dR/dt`` by a central difference of
:func:`~uavgames.models.rotations.euler_to_rotation` and reads ``w`` off the skew part.  On a linear
ramp ``eta_d(t) = eta_0 + c t`` the controller's backward difference of ``eta_d`` is exact, so its
``rates_des`` must match to the finite-difference error.
"""

import numpy as np
import pytest

from uavgames.control.attitude import AttitudePID, AttitudeState, attitude_control, wrap_angle
from uavgames.models.quadrotor import QuadrotorParams
from uavgames.models.rotations import euler_to_rotation

P = QuadrotorParams()
PID = AttitudePID()
T = 0.002


def body_rate_fd(eta_of_t, t: float, h: float = 1e-5) -> np.ndarray:
    """w with [w]_x = R^T dR/dt, dR/dt by a central difference of R(eta_d(t)) (shape (..., 3))."""
    R = euler_to_rotation(eta_of_t(t))
    dR = (euler_to_rotation(eta_of_t(t + h)) - euler_to_rotation(eta_of_t(t - h))) / (2 * h)
    W = np.swapaxes(R, -1, -2) @ dR
    S = 0.5 * (W - np.swapaxes(W, -1, -2))  # skew part (the symmetric part is O(h^2))
    return np.stack([S[..., 2, 1], S[..., 0, 2], S[..., 1, 0]], axis=-1)


RAMPS = [
    (np.array([0.3, -0.4, 0.2]), np.array([0.5, -0.8, 1.2])),
    (np.array([-0.6, 0.5, -1.0]), np.array([-0.3, 0.4, -2.0])),
    (np.array([0.1, 0.9, 3.0]), np.array([0.0, 0.0, 1.5])),  # pure yaw ramp at 0.9 rad pitch, through +-pi
]


@pytest.mark.parametrize("eta0, rate", RAMPS)
def test_body_rate_command_is_the_frame_rate_of_a_ramping_command(eta0, rate):
    def eta_d(t):
        return eta0 + rate * t

    state = AttitudeState.zeros()
    checked = 0
    for k in range(40):
        t = k * T
        cmd = eta_d(t).copy()
        cmd[2] = wrap_angle(cmd[2])  # the command as the outer loop gives it: yaw in (-pi, pi]
        _, state, rates = attitude_control(state, cmd, np.zeros(3), cmd, 0.0, P, PID, T)
        if k == 0:
            np.testing.assert_array_equal(rates, 0.0)  # no previous sample: eta_d' = 0
            continue
        w_ref = body_rate_fd(eta_d, t)
        np.testing.assert_allclose(rates, w_ref, rtol=0, atol=1e-8)
        checked += 1
    assert checked == 39
    # the conversion matters here: the body rates are not the Euler rates
    assert np.max(np.abs(body_rate_fd(eta_d, 0.01) - rate)) > 0.2


def test_batched_ramps_and_the_d_term_sees_the_body_rate():
    """A batch of ramps at once; measuring the true frame rate (from R) with zero attitude error gives
    zero PID output, i.e. every rotor at hover speed: D acts on (p_d, q_d, r_d) - w, in body axes."""
    eta0 = np.stack([e for e, _ in RAMPS])
    rate = np.stack([c for _, c in RAMPS])

    def eta_d(t):
        return eta0 + rate * t

    state = AttitudeState.zeros((3,))
    for k in range(6):
        t = k * T
        cmd = eta_d(t)
        cmd[:, 2] = wrap_angle(cmd[:, 2])
        omega = body_rate_fd(eta_d, t) if k else np.zeros((3, 3))
        rotor, state, rates = attitude_control(state, cmd, omega, cmd, np.zeros(3), P, PID, T)
        if k:
            np.testing.assert_allclose(rates, omega, atol=1e-8)
            np.testing.assert_allclose(rotor, P.omega_hover, rtol=0, atol=1e-6)
