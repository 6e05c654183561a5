"""Tests of uavgames.models.rotations (ZYX Euler angles, quaternions, matrices)."""

from __future__ import annotations

import numpy as np
import pytest

from uavgames.models.rotations import (
    euler_to_quat,
    euler_to_rotation,
    quat_to_euler,
    quat_to_rotation,
)


def seed_R_earth_to_body(phi: float, theta: float, psi: float) -> np.ndarray:
    """Seed (2.4) written out literally: Earth-to-body R (ZYX, 3-2-1)."""
    c, s = np.cos, np.sin
    return np.array(
        [
            [c(theta) * c(psi), c(theta) * s(psi), -s(theta)],
            [
                s(phi) * s(theta) * c(psi) - c(phi) * s(psi),
                s(phi) * s(theta) * s(psi) + c(phi) * c(psi),
                s(phi) * c(theta),
            ],
            [
                c(phi) * s(theta) * c(psi) + s(phi) * s(psi),
                c(phi) * s(theta) * s(psi) - s(phi) * c(psi),
                c(phi) * c(theta),
            ],
        ]
    )


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product, scalar first."""
    w1, v1 = a[0], a[1:]
    w2, v2 = b[0], b[1:]
    return np.concatenate([[w1 * w2 - v1 @ v2], w1 * v2 + w2 * v1 + np.cross(v1, v2)])


@pytest.fixture
def eta() -> np.ndarray:
    rng = np.random.default_rng(0)
    e = rng.uniform(-np.pi, np.pi, size=(200, 3))
    e[:, 1] = rng.uniform(-np.pi / 2 + 1e-3, np.pi / 2 - 1e-3, size=200)
    return e


def test_rotation_is_transpose_of_seed_2_4(eta):
    R_EB = euler_to_rotation(eta)
    assert R_EB.shape == (200, 3, 3)
    for e, M in zip(eta, R_EB):
        np.testing.assert_allclose(M, seed_R_earth_to_body(*e).T, atol=1e-12)


def test_rotation_is_orthonormal_and_elementary_order(eta):
    R = euler_to_rotation(eta)
    np.testing.assert_allclose(R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(3), R.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
    # body z axis tilts toward +x for positive pitch, toward -y for positive roll
    np.testing.assert_allclose(euler_to_rotation([0.0, 0.3, 0.0])[:, 2], [np.sin(0.3), 0, np.cos(0.3)], atol=1e-15)
    np.testing.assert_allclose(euler_to_rotation([0.3, 0.0, 0.0])[:, 2], [0, -np.sin(0.3), np.cos(0.3)], atol=1e-15)


def test_quat_unit_norm_and_matches_rotation(eta):
    q = euler_to_quat(eta)
    assert q.shape == (200, 4)
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-14)
    np.testing.assert_allclose(quat_to_rotation(q), euler_to_rotation(eta), atol=1e-12)


def test_quat_rotates_body_vectors_into_earth(eta):
    rng = np.random.default_rng(1)
    q = euler_to_quat(eta)
    R = euler_to_rotation(eta)
    for qi, Ri in zip(q[:20], R[:20]):
        v_b = rng.normal(size=3)
        conj = qi * np.array([1.0, -1.0, -1.0, -1.0])
        v_e = quat_mul(quat_mul(qi, np.concatenate([[0.0], v_b])), conj)
        np.testing.assert_allclose(v_e[0], 0.0, atol=1e-12)
        np.testing.assert_allclose(v_e[1:], Ri @ v_b, atol=1e-12)


def test_round_trip(eta):
    back = quat_to_euler(euler_to_quat(eta))
    np.testing.assert_allclose(back, eta, atol=1e-9)
    # and with the sign-flipped quaternion (same rotation)
    np.testing.assert_allclose(quat_to_euler(-euler_to_quat(eta)), eta, atol=1e-9)


def test_vectorised_over_leading_axes(eta):
    e = eta[:24].reshape(2, 3, 4, 3)
    q = euler_to_quat(e)
    assert q.shape == (2, 3, 4, 4)
    assert euler_to_rotation(e).shape == (2, 3, 4, 3, 3)
    assert quat_to_euler(q).shape == (2, 3, 4, 3)
    np.testing.assert_allclose(q.reshape(-1, 4), euler_to_quat(eta[:24]))
    # single vector
    np.testing.assert_allclose(euler_to_quat([0.0, 0.0, 0.0]), [1.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(euler_to_quat([0.0, 0.0, np.pi / 2]), [np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)], atol=1e-15)


def test_bad_shapes():
    with pytest.raises(ValueError):
        euler_to_quat(np.zeros(4))
    with pytest.raises(ValueError):
        quat_to_euler(np.zeros(3))
    with pytest.raises(ValueError):
        euler_to_rotation(1.0)
