"""MAVLink's NED frames against the package's Earth frame, converted once, here.

The package's Earth frame is North-West-Up (x north, y west, z up; seed chapter 2 and section 5.4),
MAVLink's local frame is North-East-Down.  The map is the rotation by pi about x,
``T = diag(1, -1, -1)`` (proper: det = +1), so

* positions and velocities: ``p_ned = T p``;
* attitude: ``R_ned = T R T`` (body axes forward-left-up <-> forward-right-down), which for the
  ZYX Euler angles is ``(roll, pitch, yaw)_ned = (phi, -theta, -psi)``;
* quaternions (``[w, x, y, z]``): ``q_ned = (w, x, -y, -z)``.

Every function is its own inverse.
"""

from __future__ import annotations

import numpy as np

__all__ = ["T_NED", "vec_to_ned", "vec_from_ned", "euler_to_ned", "euler_from_ned", "quat_to_ned", "quat_from_ned"]

T_NED = np.diag([1.0, -1.0, -1.0])


def vec_to_ned(v) -> np.ndarray:
    """Position or velocity (..., 3): z-up (NWU) -> NED."""
    v = np.asarray(v, float)
    return v * np.array([1.0, -1.0, -1.0])


vec_from_ned = vec_to_ned


def euler_to_ned(eta) -> np.ndarray:
    """ZYX Euler angles (..., 3) ``(phi, theta, psi)`` of the z-up frame -> MAVLink's ``(roll, pitch, yaw)``."""
    eta = np.asarray(eta, float)
    return eta * np.array([1.0, -1.0, -1.0])


euler_from_ned = euler_to_ned


def quat_to_ned(q) -> np.ndarray:
    """Unit quaternion ``[w, x, y, z]`` (..., 4) of the body-to-Earth rotation, z-up -> NED."""
    q = np.asarray(q, float)
    return q * np.array([1.0, 1.0, -1.0, -1.0])


quat_from_ned = quat_to_ned
