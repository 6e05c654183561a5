"""Backstepping outer position loop (seed Theorem 1, eqs. 2.21-2.33).

``F_d = m V_d' - F_g + m (K1 + K2) x1' + m (I + K1 K2) x1``  (2.22 = 2.30)

with ``x1 = xi_d - xi`` and ``x1' = x2 = V_d - V`` (2.21), which gives the error
dynamics ``x' = J x`` (2.33) when ``F = F_d``.  The expansion of
``m V_d' - F_g - m x2v' + m x1 - m K2 x2~`` (first line of 2.30) into the second
line uses ``x1' = x2``, ``x2v = -K1 x1`` and ``x2~ = x2v - x2``; both lines are
implemented and tested equal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uavgames.errors import NotPositiveDefiniteError, ShapeError
from uavgames.models.quadrotor import QuadrotorParams


def _diag3(name: str, k) -> np.ndarray:
    k = np.asarray(k, dtype=float)
    if k.shape == (3, 3):
        if np.count_nonzero(k - np.diag(np.diag(k))):
            raise ShapeError(f"{name} must be diagonal (seed 2.27, 2.30); got off-diagonal entries")
        k = np.diag(k)
    if k.shape != (3,):
        raise ShapeError(f"{name} must be 3 diagonal entries or a diagonal 3x3 matrix; got shape {k.shape}")
    if not np.all(np.isfinite(k)) or np.any(k <= 0):
        raise NotPositiveDefiniteError(f"{name} must be positive definite (all diagonal entries > 0); got {k.tolist()}")
    return k


@dataclass(frozen=True)
class BacksteppingGains:
    """Diagonal gains K1, K2 of (2.22); seed section 2.4.3: (2, 2, 3) and (1.5, 1.5, 3)."""

    K1: tuple[float, float, float] = (2.0, 2.0, 3.0)
    K2: tuple[float, float, float] = (1.5, 1.5, 3.0)

    def __post_init__(self) -> None:
        object.__setattr__(self, "K1", tuple(_diag3("K1", self.K1).tolist()))
        object.__setattr__(self, "K2", tuple(_diag3("K2", self.K2).tolist()))

    @property
    def k1(self) -> np.ndarray:
        return np.asarray(self.K1)

    @property
    def k2(self) -> np.ndarray:
        return np.asarray(self.K2)

    @property
    def kp(self) -> np.ndarray:
        """Diagonal of I + K1 K2 (position-error gain of 2.22)."""
        return 1.0 + self.k1 * self.k2

    @property
    def kd(self) -> np.ndarray:
        """Diagonal of K1 + K2 (velocity-error gain of 2.22)."""
        return self.k1 + self.k2


def error_matrix(gains: BacksteppingGains) -> np.ndarray:
    """J of (2.33): ``[[0, I], [-(K1 K2 + I), -(K1 + K2)]]``, shape (6, 6)."""
    return np.block([[np.zeros((3, 3)), np.eye(3)], [-np.diag(gains.kp), -np.diag(gains.kd)]])


def desired_force(
    pos_err: np.ndarray, vel_err: np.ndarray, acc_des: np.ndarray, gains: BacksteppingGains,
    params: QuadrotorParams,
) -> np.ndarray:
    """Desired force F_d of (2.22), Earth frame, shape (..., 3) [N].

    Parameters
    ----------
    pos_err : (..., 3) array
        x1 = xi_d - xi.
    vel_err : (..., 3) array
        x2 = x1' = V_d - V.
    acc_des : (..., 3) array
        V_d'.
    """
    m = params.mass
    f = m * (acc_des + gains.kd * vel_err + gains.kp * pos_err)
    f[..., 2] += params.weight  # -F_g = [0, 0, m g]
    return f


def desired_force_lyapunov_form(
    pos_err: np.ndarray, vel_err: np.ndarray, acc_des: np.ndarray, gains: BacksteppingGains,
    params: QuadrotorParams,
) -> np.ndarray:
    """First line of (2.30): ``m V_d' - F_g - m x2v' + m x1 - m K2 x2~``.

    With ``x2v = -K1 x1`` (so ``x2v' = -K1 x1' = -K1 x2``) and ``x2~ = x2v - x2``.
    Used as an independent check of the expanded form (2.22).
    """
    m = params.mass
    x2v = -gains.k1 * pos_err
    x2v_dot = -gains.k1 * vel_err
    x2_tilde = x2v - vel_err
    f = m * acc_des - m * x2v_dot + m * pos_err - m * gains.k2 * x2_tilde
    f[..., 2] += params.weight
    return f


def lyapunov_value(pos_err: np.ndarray, vel_err: np.ndarray, gains: BacksteppingGains) -> np.ndarray:
    """V of (2.28): ``x1'x1/2 + x2~'x2~/2`` with ``x2~ = -K1 x1 - x2``; shape (...,)."""
    x2_tilde = -gains.k1 * pos_err - vel_err
    return 0.5 * np.sum(pos_err**2, axis=-1) + 0.5 * np.sum(x2_tilde**2, axis=-1)


def lyapunov_rate_ideal(pos_err: np.ndarray, vel_err: np.ndarray, gains: BacksteppingGains) -> np.ndarray:
    """V' of (2.32) when F = F_d: ``-x1' K1 x1 - x2~' K2 x2~``; shape (...,)."""
    x2_tilde = -gains.k1 * pos_err - vel_err
    return -np.sum(gains.k1 * pos_err**2, axis=-1) - np.sum(gains.k2 * x2_tilde**2, axis=-1)
