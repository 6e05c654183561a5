"""Behaviour of the inner loop that the mutation run found unpinned (docs/mutation.md).

Oracles are computed here by hand from the seed's formulas, not through the module:
Omega_h = sqrt(m g / (4 k)) (2.17), dOmega_net = m w_d' / (8 k Omega_h) (2.18), and the rows of the
mixer (2.16) written out: Omega_1 = b - dth + dpsi, Omega_2 = b - dphi - dpsi, Omega_3 = b + dth + dpsi,
Omega_4 = b + dphi - dpsi with b = Omega_h + dOmega_net.
"""

import math

import numpy as np
import pytest

from uavgames.control.attitude import AttitudePID, AttitudeState, attitude_control
from uavgames.control.backstepping import BacksteppingGains, lyapunov_rate_ideal
from uavgames.models.quadrotor import QuadrotorParams

M, K, G = 0.467, 8e-6, 9.81
P = QuadrotorParams(mass=M, k_thrust=K, g=G)
PID = AttitudePID()
T = 0.002


def _hand_hover(wdot: float) -> float:
    om_h = math.sqrt(M * G / (4.0 * K))
    return om_h + M * wdot / (8.0 * K * om_h)


def _step(eta_des, wdot, params=P, state=None, eta=None):
    state = AttitudeState.zeros() if state is None else state
    eta = np.zeros(3) if eta is None else eta
    return attitude_control(state, eta, np.zeros(3), np.asarray(eta_des, float), wdot, params, PID, T)


@pytest.mark.parametrize("wdot", [2.0, -1.5, 0.25])
def test_collective_rotor_speed_follows_2_17_2_18_for_nonzero_wdot(wdot):
    rotor, _, _ = _step(np.zeros(3), wdot)
    np.testing.assert_allclose(rotor, _hand_hover(wdot), rtol=1e-14)
    # a climb command speeds every rotor up, a descent slows them
    om_h = math.sqrt(M * G / (4.0 * K))
    assert np.all(np.sign(rotor - om_h) == np.sign(wdot))


def test_wdot_and_attitude_error_combine_through_the_mixer_rows():
    """First sample: no derivative, no integral, so dOmega = P * e (2.15)."""
    e = np.array([0.02, -0.03, 0.04])
    wdot = 1.2
    rotor, _, _ = _step(e, wdot)
    b = _hand_hover(wdot)
    dphi, dth, dpsi = 6.42 * e[0], 6.42 * e[1], 4.82 * e[2]
    expected = [b - dth + dpsi, b - dphi - dpsi, b + dth + dpsi, b + dphi - dpsi]
    np.testing.assert_allclose(rotor, expected, rtol=1e-14)


def test_batched_wdot_gives_one_collective_change_per_vehicle():
    wdot = np.array([-1.0, 0.0, 3.0])
    state = AttitudeState.zeros((3,))
    rotor, _, _ = attitude_control(state, np.zeros((3, 3)), np.zeros((3, 3)), np.zeros((3, 3)), wdot, P, PID, T)
    for i, w in enumerate(wdot):
        np.testing.assert_allclose(rotor[i], _hand_hover(w), rtol=1e-14)


def test_saturating_collective_command_hits_both_rotor_bounds():
    om_max = 500.0
    p = QuadrotorParams(mass=M, k_thrust=K, g=G, omega_max=om_max)
    up, _, _ = _step(np.zeros(3), 100.0, params=p)  # unclipped: about 378 + 1929 rad/s
    assert _hand_hover(100.0) > om_max
    np.testing.assert_array_equal(up, np.full(4, om_max))
    down, _, _ = _step(np.zeros(3), -100.0, params=p)  # unclipped: about -1551 rad/s
    assert _hand_hover(-100.0) < 0
    np.testing.assert_array_equal(down, np.zeros(4))


def test_large_roll_error_saturates_opposite_rotors_at_zero_and_omega_max():
    """dphi = 6.42 * 100 = 642 rad/s: Omega_2 = b - 642 < 0 -> 0, Omega_4 = b + 642 > 500 -> 500."""
    om_max = 500.0
    p = QuadrotorParams(mass=M, k_thrust=K, g=G, omega_max=om_max)
    rotor, _, _ = _step([100.0, 0.0, 0.0], 0.0, params=p)
    b = _hand_hover(0.0)
    np.testing.assert_array_equal(rotor[[1, 3]], [0.0, om_max])
    np.testing.assert_allclose(rotor[[0, 2]], b, rtol=1e-14)  # untouched rows stay unclipped


def test_default_params_only_clip_below():
    """omega_max = inf: a large command is not capped, a negative one is clipped to 0."""
    rotor, _, _ = _step([100.0, 0.0, 0.0], 0.0)
    b = _hand_hover(0.0)
    assert rotor[1] == 0.0
    assert rotor[3] == pytest.approx(b + 642.0, rel=1e-14)


def test_state_keeps_its_own_copy_of_the_command():
    """A caller that reuses one command buffer must not change the stored previous command.

    With eta_des_prev aliased to the buffer, the next sample's backward difference is 0 and the
    desired body rate (2.14) vanishes; with a copy it is (eta_1 - eta_0) / T.
    """
    buf = np.array([0.0, 0.0, 0.1])
    _, state, _ = _step(buf, 0.0)
    buf[2] = 0.1 + 0.004  # reuse the buffer for the next command
    _, _, rates = _step(buf, 0.0, state=state)
    # at phi = theta = 0, (2.14) gives (p, q, r) = (phi', theta', psi')
    np.testing.assert_allclose(rates, [0.0, 0.0, 0.004 / T], rtol=1e-9)


def test_lyapunov_rate_ideal_is_per_sample_for_a_batch():
    """(2.32) for a batch of error samples equals the single-sample values stacked."""
    g = BacksteppingGains()
    rng = np.random.default_rng(3)
    x1, x2 = rng.normal(size=(5, 3)), rng.normal(size=(5, 3))
    k1, k2 = np.array([2.0, 2.0, 3.0]), np.array([1.5, 1.5, 3.0])
    hand = [-(k1 * a**2).sum() - (k2 * (-k1 * a - b) ** 2).sum() for a, b in zip(x1, x2)]
    out = lyapunov_rate_ideal(x1, x2, g)
    assert out.shape == (5,)
    np.testing.assert_allclose(out, hand, rtol=1e-13)


def test_pid_gains_are_stored_as_floats():
    """Integer or numeric-string gains (e.g. from a YAML file) become floats, as annotated."""
    pid = AttitudePID(P=(6, 6, 5), D=("5.54", "5.54", "7.89"))
    assert pid.P == (6.0, 6.0, 5.0) and all(type(v) is float for v in pid.P)
    assert pid.D == (5.54, 5.54, 7.89) and all(type(v) is float for v in pid.D)
