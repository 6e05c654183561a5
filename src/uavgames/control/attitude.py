"""Inner attitude loop: desired body rates (2.14), PID (2.15), rotor mixing
(2.16)-(2.18); the torques and thrust then follow from (2.19)-(2.20) in
:func:`uavgames.models.quadrotor.rotor_wrench`.

Discrete-time realisation (the seed gives the continuous law only), at the
control period ``T``:

* ``eta_d'`` is the backward difference of the commanded Euler angles
  (zero at the first sample); yaw differences are wrapped to (-pi, pi];
* the integral term is a forward-rectangle sum ``int += T e``, updated after use
  of the current error;
* rotor commands are clipped to ``[0, omega_max]`` (a rotor cannot spin
  backwards to make negative thrust).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uavgames.errors import ParameterError, ShapeError
from uavgames.models.quadrotor import QuadrotorParams, body_rates_from_euler_rates

#: Mixing matrix of (2.16): rows Omega_1..4, columns (Omega_h + dOmega_net, dphi, dtheta, dpsi).
MIXER = np.array(
    [
        [1.0, 0.0, -1.0, 1.0],
        [1.0, -1.0, 0.0, -1.0],
        [1.0, 0.0, 1.0, 1.0],
        [1.0, 1.0, 0.0, -1.0],
    ]
)


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Wrap angles to (-pi, pi]."""
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


def _gain3(name: str, v) -> tuple[float, float, float]:
    a = np.asarray(v, dtype=float).ravel()
    if a.shape != (3,):
        raise ShapeError(f"attitude PID gain {name} needs 3 entries (roll, pitch, yaw); got {a.size}")
    if not np.all(np.isfinite(a)) or np.any(a < 0):
        raise ParameterError(f"attitude PID gain {name} must be finite and >= 0; got {a.tolist()}")
    return tuple(a.tolist())


@dataclass(frozen=True)
class AttitudePID:
    """PID gains of (2.15), seed Table 1 (roll, pitch, yaw); outputs rotor-speed
    changes in rad/s per rad (P), per rad/s (D) and per rad s (I)."""

    P: tuple[float, float, float] = (6.42, 6.42, 4.82)
    D: tuple[float, float, float] = (5.54, 5.54, 7.89)
    I: tuple[float, float, float] = (1.85, 1.85, 0.11)

    def __post_init__(self) -> None:
        for name in ("P", "D", "I"):
            object.__setattr__(self, name, _gain3(name, getattr(self, name)))


@dataclass(frozen=True)
class AttitudeState:
    """Memory of the inner loop: PID integrals and the previous commanded angles.

    Arrays have shape (..., 3); ``initialized`` is False before the first sample.
    """

    integral: np.ndarray
    eta_des_prev: np.ndarray
    initialized: bool = False

    @classmethod
    def zeros(cls, batch_shape: tuple[int, ...] = ()) -> "AttitudeState":
        z = np.zeros(batch_shape + (3,))
        return cls(integral=z, eta_des_prev=z.copy(), initialized=False)


def hover_delta(params: QuadrotorParams, wdot_des: np.ndarray) -> np.ndarray:
    """Delta Omega_net = m w_d' / (8 k Omega_h) (2.18) [rad/s]."""
    return params.mass * np.asarray(wdot_des) / (8.0 * params.k_thrust * params.omega_hover)


def attitude_control(
    state: AttitudeState,
    eta: np.ndarray,
    omega: np.ndarray,
    eta_des: np.ndarray,
    wdot_des: np.ndarray,
    params: QuadrotorParams,
    pid: AttitudePID,
    period: float,
) -> tuple[np.ndarray, AttitudeState, np.ndarray]:
    """One sample of the inner loop.

    Parameters
    ----------
    state : AttitudeState
    eta, omega : (..., 3) arrays
        Measured Euler angles and body rates.
    eta_des : (..., 3) array
        Commanded (phi_d, theta_d, psi_d) from (2.10)-(2.11).
    wdot_des : (...,) array
        Desired body vertical acceleration (2.13).
    params, pid : QuadrotorParams, AttitudePID
    period : float
        Control period T [s].

    Returns
    -------
    rotor_speed : (..., 4) array
        Omega_1d..Omega_4d after clipping to [0, omega_max] [rad/s].
    new_state : AttitudeState
    rates_des : (..., 3) array
        (p_d, q_d, r_d) of (2.14).
    """
    if state.initialized:
        d_eta = eta_des - state.eta_des_prev
        d_eta[..., 2] = wrap_angle(d_eta[..., 2])
        eta_des_dot = d_eta / period
    else:
        eta_des_dot = np.zeros_like(eta_des)
    rates_des = body_rates_from_euler_rates(eta_des, eta_des_dot)  # (2.14)
    err = eta_des - eta
    err[..., 2] = wrap_angle(err[..., 2])
    P, D, I = np.asarray(pid.P), np.asarray(pid.D), np.asarray(pid.I)
    delta = P * err + D * (rates_des - omega) + I * state.integral  # (2.15)
    base = params.omega_hover + hover_delta(params, wdot_des)  # (2.17)-(2.18)
    cmd = np.concatenate([np.asarray(base)[..., None], delta], axis=-1)
    rotor = cmd @ MIXER.T  # (2.16)
    rotor = np.clip(rotor, 0.0, params.omega_max)
    new_state = AttitudeState(
        integral=state.integral + period * err, eta_des_prev=np.array(eta_des, copy=True), initialized=True
    )
    return rotor, new_state, rates_des
