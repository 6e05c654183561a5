"""Behaviour of models.quadrotor and models.rotations that the older tests left open (issue 13,
mutation survivors): (2.19)-(2.20) with four different rotor speeds, batch shapes, parameter
validation at its boundaries, non-unit and degenerate quaternions, gimbal lock under rounding."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from uavgames.errors import NotFiniteError, ParameterError, ShapeError
from uavgames.models.quadrotor import (
    QuadrotorParams,
    body_rates_from_euler_rates,
    check_state,
    rotor_wrench,
)
from uavgames.models.rotations import euler_to_quat, euler_to_rotation, quat_to_euler, quat_to_rotation

# --------------------------------------------------------------------------- (2.19)-(2.20)


def test_rotor_wrench_by_hand_with_four_different_rotor_speeds():
    p = QuadrotorParams(arm=0.2, k_thrust=1e-5, d_drag=3e-7)
    w = np.array([100.0, 200.0, 300.0, 400.0])  # squares 1e4, 4e4, 9e4, 16e4
    mu, tau = rotor_wrench(p, w)
    assert mu == pytest.approx(1e-5 * 30e4, rel=1e-15)
    lk = 0.2 * 1e-5
    np.testing.assert_allclose(tau, [lk * (16e4 - 4e4), lk * (9e4 - 1e4), 3e-7 * (1e4 + 9e4 - 4e4 - 16e4)],
                               rtol=1e-14)
    # each rotor alone: its thrust and its signed torque row of (2.19)
    rows = {0: (0, -lk, 3e-7), 1: (-lk, 0, -3e-7), 2: (0, lk, 3e-7), 3: (lk, 0, -3e-7)}
    for i, row in rows.items():
        one = np.zeros(4)
        one[i] = 1.0
        mu_i, tau_i = rotor_wrench(p, one)
        assert mu_i == pytest.approx(1e-5, rel=1e-15)
        np.testing.assert_allclose(tau_i, row, rtol=1e-15, atol=0)


def test_rotor_wrench_batches_over_leading_axes():
    p = QuadrotorParams()
    rng = np.random.default_rng(3)
    w = rng.uniform(100, 600, size=(5, 2, 4))
    mu, tau = rotor_wrench(p, w)
    assert mu.shape == (5, 2) and tau.shape == (5, 2, 3)
    for idx in np.ndindex(5, 2):
        m1, t1 = rotor_wrench(p, w[idx])
        assert mu[idx] == m1
        np.testing.assert_array_equal(tau[idx], t1)


def test_body_rates_batch_and_a_hand_value():
    eta = np.array([0.3, -0.2, 1.0])
    deta = np.array([0.5, -0.1, 0.7])
    sf, cf, st, ct = np.sin(0.3), np.cos(0.3), np.sin(-0.2), np.cos(-0.2)
    expect = [0.5 - st * 0.7, cf * -0.1 + ct * sf * 0.7, -sf * -0.1 + ct * cf * 0.7]
    np.testing.assert_allclose(body_rates_from_euler_rates(eta, deta), expect, rtol=1e-15)
    batch = body_rates_from_euler_rates(np.tile(eta, (4, 1)), np.tile(deta, (4, 1)))
    assert batch.shape == (4, 3)
    np.testing.assert_allclose(batch, np.tile(expect, (4, 1)), rtol=1e-15)


# --------------------------------------------------------------------------- parameters


def test_params_inertia_is_a_tuple_of_three_floats_from_any_sequence():
    for given in ([1, 2, 3], np.array([[1e-3, 2e-3, 3e-3]]), (4e-3, 5e-3, 6e-3)):
        p = QuadrotorParams(inertia=given)
        assert isinstance(p.inertia, tuple) and len(p.inertia) == 3
        assert all(type(v) is float for v in p.inertia)
        np.testing.assert_array_equal(p.inertia, np.ravel(given).astype(float))
    assert QuadrotorParams(inertia=[1, 2, 3]).inertia == (1.0, 2.0, 3.0)


@pytest.mark.parametrize("given, match", [
    ((1.0, 2.0), "inertia must have 3 entries"),
    ((1.0, 2.0, 3.0, 4.0), "inertia must have 3 entries"),
    ((1.0, 0.0, 3.0), r"inertia\[1\] must be a positive finite number"),
    ((1.0, 2.0, -3.0), r"inertia\[2\] must be a positive finite number"),
    ((np.nan, 2.0, 3.0), r"inertia\[0\] must be a positive finite number"),
])
def test_params_reject_bad_inertia(given, match):
    with pytest.raises((ShapeError, ParameterError), match=match):
        QuadrotorParams(inertia=given)


@pytest.mark.parametrize("name", ["mass", "arm", "k_thrust", "d_drag", "g"])
@pytest.mark.parametrize("bad", [0.0, -1.0, float("inf"), float("nan")])
def test_params_reject_non_positive_constants(name, bad):
    with pytest.raises(ParameterError, match=f"{name} must be a positive finite number"):
        QuadrotorParams(**{name: bad})


@pytest.mark.parametrize("bad", [0.0, -5.0, float("nan"), float("-inf")])
def test_params_reject_bad_omega_max(bad):
    with pytest.raises(ParameterError, match="omega_max must be > 0"):
        QuadrotorParams(omega_max=bad)


def test_params_accept_small_positive_constants_and_omega_max():
    p = QuadrotorParams(mass=0.5, arm=0.05, omega_max=0.5)
    assert p.omega_max == 0.5 and p.mass == 0.5
    assert QuadrotorParams().omega_max == float("inf")


# --------------------------------------------------------------------------- check_state


def test_check_state_returns_floats_and_accepts_batches():
    x = check_state([0] * 12)
    assert x.dtype == np.float64 and x.shape == (12,)
    xb = check_state(np.zeros((3, 12), dtype=int))
    assert xb.dtype == np.float64 and xb.shape == (3, 12)
    assert check_state(np.ones((2, 5, 12))).shape == (2, 5, 12)


def test_check_state_names_the_bad_input():
    with pytest.raises(ShapeError, match="x0 must have last dimension 12"):
        check_state(np.zeros(11), name="x0")
    with pytest.raises(ShapeError, match="^x must have last dimension 12"):
        check_state(np.zeros((12, 3)))
    bad = np.zeros((2, 12))
    bad[1, 4] = np.inf
    with pytest.raises(NotFiniteError, match="^x contains NaN or inf"):
        check_state(bad)


# --------------------------------------------------------------------------- rotations


@pytest.mark.parametrize("fn, n, name", [(euler_to_rotation, 3, "eta"), (euler_to_quat, 3, "eta"),
                                         (quat_to_rotation, 4, "q"), (quat_to_euler, 4, "q")])
def test_rotation_inputs_are_named_in_shape_errors(fn, n, name):
    with pytest.raises(ShapeError, match=rf"^{name} must have shape \(\.\.\., {n}\), got \({n + 1},\)"):
        fn(np.zeros(n + 1))
    with pytest.raises(ShapeError, match=rf"^{name} must have shape"):
        fn(1.0)


def test_non_unit_quaternions_are_normalised_single_and_batched():
    eta = np.array([[[0.3, -0.4, 2.0], [1.0, 0.2, -0.5], [-0.7, 0.9, 3.0]],
                    [[0.1, 0.1, 0.1], [2.5, -1.2, 0.4], [0.0, 0.0, -3.0]]])  # (2, 3, 3)
    q = euler_to_quat(eta)
    scale = np.arange(1.0, 7.0).reshape(2, 3, 1) * 0.7  # different per quaternion
    R = euler_to_rotation(eta)
    np.testing.assert_allclose(quat_to_rotation(q * scale), R, atol=1e-14)
    np.testing.assert_allclose(quat_to_euler(q * scale), eta, atol=1e-13)
    for idx in np.ndindex(2, 3):  # one quaternion at a time, shape (4,)
        Ri = quat_to_rotation(3.0 * q[idx])
        assert Ri.shape == (3, 3)
        np.testing.assert_allclose(Ri, R[idx], atol=1e-14)
        ei = quat_to_euler(0.25 * q[idx])
        assert ei.shape == (3,)
        np.testing.assert_allclose(ei, eta[idx], atol=1e-13)


def test_integer_inputs_give_float_results():
    np.testing.assert_array_equal(euler_to_rotation([0, 0, 0]), np.eye(3))
    np.testing.assert_array_equal(quat_to_rotation([2, 0, 0, 0]), np.eye(3))
    np.testing.assert_array_equal(quat_to_euler([1, 0, 0, 0]), [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(euler_to_quat([0, 0, 0]), [1.0, 0.0, 0.0, 0.0])


def test_zero_quaternion_gives_nan_without_a_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        R = quat_to_rotation(np.zeros(4))
        e = quat_to_euler(np.zeros((2, 4)))
    assert np.isnan(R).all() and np.isnan(e).all()


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_gimbal_lock_pitch_is_plus_minus_half_pi_even_when_rounding_overshoots(sign):
    s = np.sqrt(0.5)
    q = np.array([s, 0.0, sign * s, 0.0])  # pitch +-pi/2 exactly; 2 (w y - z x) rounds to +-(1 + 2^-52)
    qn = q / np.linalg.norm(q)
    assert abs(2.0 * (qn[0] * qn[2])) > 1.0  # the overshoot this test is about
    eta = quat_to_euler(q)
    assert np.all(np.isfinite(eta))
    assert eta[1] == sign * np.pi / 2


def test_single_precision_inputs_are_converted_to_double_first():
    """float32 angles or quaternions (a logged attitude) give the double-precision result."""
    rng = np.random.default_rng(8)
    eta32 = rng.uniform(-1.5, 1.5, size=(50, 3)).astype(np.float32)
    eta64 = eta32.astype(np.float64)
    np.testing.assert_array_equal(euler_to_rotation(eta32), euler_to_rotation(eta64))
    np.testing.assert_array_equal(euler_to_quat(eta32), euler_to_quat(eta64))
    q32 = (euler_to_quat(eta64) * 1.7).astype(np.float32)
    q64 = q32.astype(np.float64)
    np.testing.assert_array_equal(quat_to_rotation(q32), quat_to_rotation(q64))
    np.testing.assert_array_equal(quat_to_euler(q32), quat_to_euler(q64))
