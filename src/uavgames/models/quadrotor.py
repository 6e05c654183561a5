"""Nonlinear 6-DOF quadrotor with Euler-angle attitude (seed eqs. 2.1-2.6, 2.19-2.20).

Frame and sign conventions (one set for the whole package, see
docs/architecture.md):

* Earth frame: x, y horizontal, **z up**; gravity ``F_g = [0, 0, -m g]``.
* Body frame: origin at the centre of mass, thrust along **+z_B**.
* Attitude: Euler angles ``eta = (phi, theta, psi)`` of the yaw-pitch-roll
  (3-2-1) sequence; the seed's ``R`` (2.4) maps Earth to body, so body to
  Earth is ``R.T`` and the thrust in the Earth frame is ``R.T @ [0, 0, mu]``
  (2.6).
* Rotor layout implied by (2.19): rotor 1 on +x_B, rotor 2 on -y_B, rotor 3
  on -x_B, rotor 4 on +y_B (so ``lk(W4^2 - W2^2)`` is a positive roll torque
  and ``lk(W3^2 - W1^2)`` a positive pitch torque); yaw reaction
  ``d(W1^2 + W3^2 - W2^2 - W4^2)`` as written in (2.19).

All functions are pure and broadcast over leading axes: a state may be
``(12,)`` for one agent or ``(N, 12)`` for N agents at once.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from uavgames.constants import G
from uavgames.errors import NotFiniteError, ParameterError, ShapeError
from uavgames.models.layout import EULER, N_STATE, OMEGA, PHI, POS, PSI, THETA, VEL, VX, VY, VZ
from uavgames.models.layout import P as P_
from uavgames.models.layout import Q as Q_
from uavgames.models.layout import R as R_


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not np.isfinite(value) or value <= 0.0:
        raise ParameterError(f"{name} must be a positive finite number, got {value!r}")
    return value


@dataclass(frozen=True)
class QuadrotorParams:
    """Vehicle constants of the AR.Drone 2.0 of seed section 2.4.3.

    Parameters
    ----------
    mass : float
        m [kg]; seed: 0.467 kg.
    arm : float
        l, lever arm from centre to rotor [m]; seed: 0.1785 m.
    k_thrust : float
        k, thrust factor [N s^2 / rad^2]; seed: 8e-6.
    d_drag : float
        d, drag (yaw-moment) factor [N m s^2 / rad^2]; seed: 2e-7.
    inertia : tuple of 3 floats
        Principal moments (I_xx, I_yy, I_zz) [kg m^2].  **The seed gives
        none.**  The default (2.24e-3, 2.99e-3, 4.80e-3) is of the order
        published for AR.Drone 2.0 identifications; it is an assumption of
        uavgames, recorded in docs/seed-notes.md.  Change it for your vehicle.
    omega_max : float
        Largest rotor speed [rad/s]; rotor commands are clipped to
        ``[0, omega_max]``.  Default ``inf`` (only the physical lower bound 0).
    g : float
        Gravity [m/s^2], default :data:`uavgames.constants.G`.
    """

    mass: float = 0.467
    arm: float = 0.1785
    k_thrust: float = 8e-6
    d_drag: float = 2e-7
    inertia: tuple[float, float, float] = (2.24e-3, 2.99e-3, 4.80e-3)
    omega_max: float = float("inf")
    g: float = field(default=G)

    def __post_init__(self) -> None:
        for name in ("mass", "arm", "k_thrust", "d_drag", "g"):
            _positive(name, getattr(self, name))
        inertia = tuple(float(v) for v in np.asarray(self.inertia, dtype=float).ravel())
        if len(inertia) != 3:
            raise ShapeError(f"inertia must have 3 entries (Ixx, Iyy, Izz), got {len(inertia)}")
        for i, v in enumerate(inertia):
            _positive(f"inertia[{i}]", v)
        object.__setattr__(self, "inertia", inertia)
        if not (float(self.omega_max) > 0.0) or np.isnan(self.omega_max):
            raise ParameterError(f"omega_max must be > 0 (inf allowed), got {self.omega_max!r}")

    @property
    def weight(self) -> float:
        """m g [N]: the thrust needed to hover."""
        return self.mass * self.g

    @property
    def omega_hover(self) -> float:
        """Omega_h = sqrt(m g / (4 k)) [rad/s] (2.17)."""
        return float(np.sqrt(self.mass * self.g / (4.0 * self.k_thrust)))

    @property
    def inertia_vector(self) -> np.ndarray:
        return np.asarray(self.inertia, dtype=float)


def check_state(x: np.ndarray, name: str = "x") -> np.ndarray:
    """Return ``x`` as a float array of shape (..., 12), or raise a named error."""
    x = np.asarray(x, dtype=float)
    if x.shape[-1:] != (N_STATE,):
        raise ShapeError(f"{name} must have last dimension {N_STATE} (layout {POS}, {VEL}, "
                         f"{EULER}, {OMEGA}); got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise NotFiniteError(f"{name} contains NaN or inf; give finite initial states")
    return x


def thrust_direction(eta: np.ndarray) -> np.ndarray:
    """Unit thrust direction in the Earth frame, ``R(eta).T @ e3`` (2.6).

    Parameters
    ----------
    eta : (..., 3) array
        Euler angles (phi, theta, psi).

    Returns
    -------
    (..., 3) array
        ``[s(phi)s(psi) + c(phi)s(theta)c(psi), -s(phi)c(psi) + c(phi)s(theta)s(psi),
        c(phi)c(theta)]``.
    """
    phi, theta, psi = eta[..., 0], eta[..., 1], eta[..., 2]
    sf, cf = np.sin(phi), np.cos(phi)
    st, ct = np.sin(theta), np.cos(theta)
    sp, cp = np.sin(psi), np.cos(psi)
    return np.stack([sf * sp + cf * st * cp, -sf * cp + cf * st * sp, cf * ct], axis=-1)


def body_rates_from_euler_rates(eta: np.ndarray, eta_dot: np.ndarray) -> np.ndarray:
    """Body rates ``w_B = W(eta) eta_dot`` (2.1), also used for (2.14).

    ``p = phi' - s(theta) psi'``, ``q = c(phi) theta' + c(theta)s(phi) psi'``,
    ``r = -s(phi) theta' + c(theta)c(phi) psi'``.
    """
    phi, theta = eta[..., 0], eta[..., 1]
    sf, cf, st, ct = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
    dphi, dtheta, dpsi = eta_dot[..., 0], eta_dot[..., 1], eta_dot[..., 2]
    return np.stack(
        [dphi - st * dpsi, cf * dtheta + ct * sf * dpsi, -sf * dtheta + ct * cf * dpsi], axis=-1
    )


def euler_rates_from_body_rates(eta: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Inverse of (2.1): ``eta_dot = W(eta)^-1 w_B``; singular at ``|theta| = pi/2``."""
    phi, theta = eta[..., 0], eta[..., 1]
    sf, cf, ct, tt = np.sin(phi), np.cos(phi), np.cos(theta), np.tan(theta)
    p, q, r = omega[..., 0], omega[..., 1], omega[..., 2]
    a = q * sf + r * cf
    return np.stack([p + a * tt, q * cf - r * sf, a / ct], axis=-1)


def rotor_wrench(params: QuadrotorParams, rotor_speed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Total thrust (2.20) and body torques (2.19) from rotor speeds.

    Parameters
    ----------
    rotor_speed : (..., 4) array
        Omega_1..Omega_4 [rad/s].

    Returns
    -------
    mu : (...,) array
        ``k * sum(Omega_i^2)`` [N].
    tau : (..., 3) array
        ``[l k (W4^2 - W2^2), l k (W3^2 - W1^2), d (W1^2 + W3^2 - W2^2 - W4^2)]`` [N m].
    """
    w2 = np.square(rotor_speed)
    lk = params.arm * params.k_thrust
    mu = params.k_thrust * (w2[..., 0] + w2[..., 1] + w2[..., 2] + w2[..., 3])
    tau = np.stack(
        [
            lk * (w2[..., 3] - w2[..., 1]),
            lk * (w2[..., 2] - w2[..., 0]),
            params.d_drag * (w2[..., 0] + w2[..., 2] - w2[..., 1] - w2[..., 3]),
        ],
        axis=-1,
    )
    return mu, tau


def dynamics(x: np.ndarray, mu: np.ndarray, tau: np.ndarray, params: QuadrotorParams) -> np.ndarray:
    """State derivative of the rigid-body quadrotor, ``x' = f(x, mu, tau)``.

    * ``xi' = V``; ``m V' = mu R^T e3 + F_g`` (2.5)-(2.6);
    * ``eta' = W(eta)^-1 w_B`` (inverse of 2.1);
    * ``I w_B' = -w_B x (I w_B) + tau_B`` -- Euler's equation.  The seed's (2.2)
      writes ``+S(w_B) I w_B``, which is Euler's equation only if ``S(w) v``
      means ``v x w``; see docs/seed-notes.md.

    Parameters
    ----------
    x : (..., 12) array
        State, layout :mod:`uavgames.models.layout`.
    mu : (...,) array
        Total thrust along +z_B [N].
    tau : (..., 3) array
        Body torques [N m].
    params : QuadrotorParams

    Returns
    -------
    (..., 12) array
    """
    # Written out component-wise (no np.cross / np.stack): this is the hot path.
    phi, theta, psi = x[..., PHI], x[..., THETA], x[..., PSI]
    p, q, r = x[..., P_], x[..., Q_], x[..., R_]
    sf, cf = np.sin(phi), np.cos(phi)
    st, ct = np.sin(theta), np.cos(theta)
    sp, cp = np.sin(psi), np.cos(psi)
    dx = np.empty_like(x)
    dx[..., POS] = x[..., VEL]
    a = np.asarray(mu) / params.mass
    dx[..., VX] = a * (sf * sp + cf * st * cp)  # (2.6)
    dx[..., VY] = a * (-sf * cp + cf * st * sp)
    dx[..., VZ] = a * (cf * ct) - params.g
    w = q * sf + r * cf  # inverse of (2.1)
    dx[..., PHI] = p + w * (st / ct)
    dx[..., THETA] = q * cf - r * sf
    dx[..., PSI] = w / ct
    ix, iy, iz = params.inertia
    dx[..., P_] = (tau[..., 0] - (iz - iy) * q * r) / ix  # Euler: I w' = tau - w x I w
    dx[..., Q_] = (tau[..., 1] - (ix - iz) * r * p) / iy
    dx[..., R_] = (tau[..., 2] - (iy - ix) * p * q) / iz
    return dx
