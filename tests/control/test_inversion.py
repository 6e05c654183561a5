"""Inverse kinematics (2.10)-(2.13): round trip through (2.6)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uavgames.control.inversion import desired_attitude
from uavgames.errors import SingularAttitudeError
from uavgames.models.quadrotor import QuadrotorParams, thrust_direction

P = QuadrotorParams()


@settings(max_examples=200, deadline=None)
@given(st.floats(-20, 20), st.floats(-20, 20), st.floats(0.05, 30), st.floats(-3.1, 3.1))
def test_round_trip_with_2_6(fx, fy, fz, psi):
    f = np.array([fx, fy, fz])
    eta, mu, wdot = desired_attitude(f, psi, P)
    assert mu > 0
    assert abs(eta[0]) < np.pi / 2 and abs(eta[1]) < np.pi / 2
    assert eta[2] == psi
    np.testing.assert_allclose(mu * thrust_direction(eta), f, rtol=1e-12, atol=1e-12 * np.abs(f).max())
    assert mu == pytest.approx(np.linalg.norm(f), rel=1e-12)
    # (2.13): body-z specific force minus the body-z component of gravity, computed
    # here from the body z axis b3 = R^T e3 (2.6), not from the code's formula
    b3 = thrust_direction(eta)
    assert wdot == pytest.approx(f @ b3 / P.mass - P.g * b3[2], rel=1e-10, abs=1e-10)


def test_hover_force_gives_level_attitude():
    eta, mu, wdot = desired_attitude(np.array([0.0, 0.0, P.weight]), 0.3, P)
    np.testing.assert_allclose(eta, [0.0, 0.0, 0.3], atol=1e-15)
    assert mu == pytest.approx(P.weight)
    assert wdot == pytest.approx(0.0, abs=1e-14)


def test_batched_matches_single():
    rng = np.random.default_rng(1)
    f = rng.normal(size=(7, 3))
    f[:, 2] = np.abs(f[:, 2]) + 1
    psi = rng.uniform(-3, 3, 7)
    eta, mu, wd = desired_attitude(f, psi, P)
    for i in range(7):
        e1, m1, w1 = desired_attitude(f[i], psi[i], P)
        np.testing.assert_array_equal(eta[i], e1)
        assert mu[i] == m1 and wd[i] == w1


@pytest.mark.parametrize("fz", [0.0, -1.0])
def test_singular_desired_force_raises(fz):
    with pytest.raises(SingularAttitudeError, match="f_zd <= 0"):
        desired_attitude(np.array([1.0, 0.0, fz]), 0.0, P)
