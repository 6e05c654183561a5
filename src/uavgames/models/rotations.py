"""Attitude conversions: ZYX (3-2-1) Euler angles, unit quaternions, matrices.

Conventions (see :mod:`uavgames.models.layout`):

* Euler angles ``eta = (phi, theta, psi)`` (roll, pitch, yaw) of the
  yaw-pitch-roll 3-2-1 sequence, i.e. the body frame is reached from the
  Earth frame by rotating ``psi`` about z, then ``theta`` about the new y,
  then ``phi`` about the new x.
* The seed's matrix (2.4) ``R`` maps Earth-frame vectors into the body
  frame (Earth-to-body).  :func:`euler_to_rotation` returns its transpose,
  the **body-to-Earth** matrix ``R_EB = R^T = Rz(psi) Ry(theta) Rx(phi)``,
  so ``v_E = R_EB @ v_B``.
* Quaternions are Hamilton, scalar first, ``q = [q0, q1, q2, q3]``
  (``[w, x, y, z]``), and rotate body vectors into the Earth frame:
  ``v_E = q * v_B * conj(q)``.  Hence ``quat_to_rotation(euler_to_quat(eta))
  == euler_to_rotation(eta)``.

All functions are vectorised over leading axes: Euler arrays have shape
``(..., 3)``, quaternions ``(..., 4)`` and matrices ``(..., 3, 3)``.
"""

from __future__ import annotations

import numpy as np

from uavgames.errors import ShapeError

__all__ = [
    "euler_to_rotation",
    "euler_to_quat",
    "quat_to_euler",
    "quat_to_rotation",
]


def _as_last(a, n: int, name: str) -> np.ndarray:
    arr = np.asarray(a, dtype=float)
    if arr.ndim == 0 or arr.shape[-1] != n:
        raise ShapeError(f"{name} must have shape (..., {n}), got {arr.shape}")
    return arr


def euler_to_rotation(eta) -> np.ndarray:
    """Body-to-Earth rotation matrix of ZYX Euler angles.

    Parameters
    ----------
    eta : array_like, shape (..., 3)
        Euler angles ``(phi, theta, psi)`` [rad].

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)
        ``R_EB = Rz(psi) @ Ry(theta) @ Rx(phi)``, the transpose of the seed's
        Earth-to-body matrix (2.4); ``v_E = R_EB @ v_B``.
    """
    eta = _as_last(eta, 3, "eta")
    phi, theta, psi = eta[..., 0], eta[..., 1], eta[..., 2]
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    out = np.empty(eta.shape[:-1] + (3, 3))
    out[..., 0, 0] = ct * cp
    out[..., 0, 1] = sf * st * cp - cf * sp
    out[..., 0, 2] = cf * st * cp + sf * sp
    out[..., 1, 0] = ct * sp
    out[..., 1, 1] = sf * st * sp + cf * cp
    out[..., 1, 2] = cf * st * sp - sf * cp
    out[..., 2, 0] = -st
    out[..., 2, 1] = sf * ct
    out[..., 2, 2] = cf * ct
    return out


def euler_to_quat(eta) -> np.ndarray:
    """Unit quaternion of ZYX Euler angles.

    Parameters
    ----------
    eta : array_like, shape (..., 3)
        Euler angles ``(phi, theta, psi)`` [rad].

    Returns
    -------
    numpy.ndarray, shape (..., 4)
        Hamilton quaternion ``[w, x, y, z]`` (scalar first) equal to
        ``qz(psi) * qy(theta) * qx(phi)``; it rotates body vectors into the
        Earth frame.  No sign canonicalisation is applied (``q`` and ``-q``
        are the same rotation).
    """
    eta = _as_last(eta, 3, "eta")
    h = 0.5 * eta
    cf, sf = np.cos(h[..., 0]), np.sin(h[..., 0])
    ct, st = np.cos(h[..., 1]), np.sin(h[..., 1])
    cp, sp = np.cos(h[..., 2]), np.sin(h[..., 2])
    q = np.empty(eta.shape[:-1] + (4,))
    q[..., 0] = cf * ct * cp + sf * st * sp
    q[..., 1] = sf * ct * cp - cf * st * sp
    q[..., 2] = cf * st * cp + sf * ct * sp
    q[..., 3] = cf * ct * sp - sf * st * cp
    return q


def quat_to_rotation(q) -> np.ndarray:
    """Rotation matrix of a quaternion.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Hamilton quaternion ``[w, x, y, z]``; it is normalised first (a zero
        quaternion gives NaN).

    Returns
    -------
    numpy.ndarray, shape (..., 3, 3)
        Matrix ``M`` with ``M @ v == q * v * conj(q)`` (body-to-Earth for the
        quaternions of this module).
    """
    q = _as_last(q, 4, "q")
    with np.errstate(invalid="ignore", divide="ignore"):
        q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    out = np.empty(q.shape[:-1] + (3, 3))
    out[..., 0, 0] = 1.0 - 2.0 * (y * y + z * z)
    out[..., 0, 1] = 2.0 * (x * y - w * z)
    out[..., 0, 2] = 2.0 * (x * z + w * y)
    out[..., 1, 0] = 2.0 * (x * y + w * z)
    out[..., 1, 1] = 1.0 - 2.0 * (x * x + z * z)
    out[..., 1, 2] = 2.0 * (y * z - w * x)
    out[..., 2, 0] = 2.0 * (x * z - w * y)
    out[..., 2, 1] = 2.0 * (y * z + w * x)
    out[..., 2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return out


def quat_to_euler(q) -> np.ndarray:
    """ZYX Euler angles of a quaternion.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Hamilton quaternion ``[w, x, y, z]`` rotating body vectors into the
        Earth frame; it is normalised first.

    Returns
    -------
    numpy.ndarray, shape (..., 3)
        ``(phi, theta, psi)`` [rad] with ``phi, psi`` in ``(-pi, pi]`` and
        ``theta`` in ``[-pi/2, pi/2]``.  The inverse of :func:`euler_to_quat`
        for ``|theta| < pi/2`` (and ``|phi|, |psi| < pi``); at
        ``|theta| = pi/2`` (gimbal lock) roll and yaw are not separable.
    """
    q = _as_last(q, 4, "q")
    with np.errstate(invalid="ignore", divide="ignore"):
        q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    out = np.empty(q.shape[:-1] + (3,))
    out[..., 0] = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    out[..., 1] = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    out[..., 2] = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return out
