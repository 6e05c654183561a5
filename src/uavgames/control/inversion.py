"""Desired attitude and thrust from a desired force (seed eqs. 2.9-2.13).

Given ``F_d`` in the Earth frame and a prescribed yaw ``psi_d``, find
``(phi_d, theta_d, mu_d)`` with ``F_d = mu_d R(eta_d)^T e3`` (2.9):

* ``theta_d = atan((f_xd c(psi_d) + f_yd s(psi_d)) / f_zd)``          (2.10)
* ``phi_d   = atan(c(theta_d) (f_xd s(psi_d) - f_yd c(psi_d)) / f_zd)`` (2.11)
* ``mu_d    = f_zd / (c(phi_d) c(theta_d))``                           (2.12)
* ``w_d'    = mu_d / m - g c(phi_d) c(theta_d)``                       (2.13)

The seed states the singular case as ``f_zd = 0``.  With roll and pitch in
``(-pi/2, pi/2)`` the product ``c(phi) c(theta)`` is positive, so (2.12) gives
a **positive** thrust only when ``f_zd > 0``; a negative ``f_zd`` would need
negative rotor thrust.  We therefore require ``f_zd > 0`` (see
docs/seed-notes.md) and raise :class:`~uavgames.errors.SingularAttitudeError`
otherwise.
"""

from __future__ import annotations

import numpy as np

from uavgames.errors import ShapeError, SingularAttitudeError
from uavgames.models.quadrotor import QuadrotorParams

#: Smallest vertical desired force accepted, as a fraction of the weight.
MIN_FZ_FRACTION = 1e-6


def feasible_force(force_des: np.ndarray, params: QuadrotorParams) -> np.ndarray:
    """Boolean mask (...,): ``f_zd`` large enough for (2.10)-(2.12) to hold."""
    return np.asarray(force_des)[..., 2] > MIN_FZ_FRACTION * params.weight


def desired_attitude(
    force_des: np.ndarray, psi_des: np.ndarray | float, params: QuadrotorParams
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inverse kinematics (2.10)-(2.13).

    Parameters
    ----------
    force_des : (..., 3) array
        Desired force F_d in the Earth frame [N].
    psi_des : float or (...,) array
        Prescribed yaw [rad].
    params : QuadrotorParams

    Returns
    -------
    eta_des : (..., 3) array
        (phi_d, theta_d, psi_d) [rad].
    mu_des : (...,) array
        Desired thrust mu_d [N] (2.12).
    wdot_des : (...,) array
        Desired body vertical acceleration w_d' [m/s^2] (2.13).

    Raises
    ------
    SingularAttitudeError
        If any ``f_zd <= 0`` (zero or downward desired force): no attitude with
        roll, pitch in (-pi/2, pi/2) and positive thrust realises it.
    """
    f = np.asarray(force_des, dtype=float)
    if f.shape[-1:] != (3,):
        raise ShapeError(f"force_des must have last dimension 3, got shape {f.shape}")
    ok = feasible_force(f, params)
    if not np.all(ok):
        bad = np.argwhere(~np.atleast_1d(ok)).ravel().tolist()
        raise SingularAttitudeError(
            f"desired force has f_zd <= 0 (entries {bad}, f_zd = "
            f"{np.atleast_1d(f[..., 2])[~np.atleast_1d(ok)].tolist()} N): a thrust along +z_B with "
            "|roll|, |pitch| < pi/2 cannot realise it (seed 2.10-2.12). Reduce the commanded "
            "downward acceleration or the gains K1, K2 so that f_zd stays positive."
        )
    psi = np.broadcast_to(np.asarray(psi_des, dtype=float), f.shape[:-1])
    sp, cp = np.sin(psi), np.cos(psi)
    fx, fy, fz = f[..., 0], f[..., 1], f[..., 2]
    theta = np.arctan((fx * cp + fy * sp) / fz)
    ct = np.cos(theta)
    phi = np.arctan(ct * (fx * sp - fy * cp) / fz)
    cphi_ctheta = np.cos(phi) * ct
    mu = fz / cphi_ctheta
    wdot = mu / params.mass - params.g * cphi_ctheta
    eta = np.stack([phi, theta, psi], axis=-1)
    return eta, mu, wdot
