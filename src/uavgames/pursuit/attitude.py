"""A rigid body whose thrust acts along body x, and its attitude (seed (3.1)-(3.2), (3.46)-(3.59)).

State of one body, named slices: ``POS`` (Earth, z up) [m], ``VEL`` (Earth) [m/s], ``QUAT``,
``OMEGA`` (body rates) [rad/s]; ``N_STATE = 13``.  Dynamics (:func:`rigid_derivative`)::

    xi' = v,   m v' = mu R(q) e1 - m g e3,   q' = 1/2 q (x) (0, w),   I w' = -w x I w + tau

The translational line is (3.3), i.e. (3.1) for the Earth-frame velocity ``v = N' v_B`` (the
transport term ``m S(w) v_B`` of (3.1) is the derivative of ``N'``); gravity is ``[0, 0, -m g]`` on
our z-up axis, where the seed's ``f_g = [0, 0, m g]`` points down a z-down one.  The rotational line
is (3.2) with the seed's ``S(w) I w = -w x I w``.

Conventions (docs/architecture.md): Earth frame z up, Hamilton scalar-first unit quaternions
``q = [q0, q1, q2, q3]`` that rotate body vectors into the Earth frame, ``v_E = q (x) v_B (x) q*``.
The seed's ``S(a)`` (printed under (3.55)) is ``S(a) b = b x a = -[a]x b``.  With it

* (3.54) ``q' = 1/2 J(q)' w_B`` is ``q' = 1/2 q (x) (0, w_B)`` (body rates), :func:`quat_rate`;
* (3.55) ``J(q) = [-q_v, S(q_v) + q0 I]`` satisfies ``J J' = I``, ``J q = 0``, :func:`J_matrix`;
* (3.56) ``N'(q) = I - 2 q0 S(q_v) + 2 S(q_v)^2 = I + 2 q0 [q_v]x + 2 [q_v]x^2`` is our body-to-Earth
  matrix, and its first column is the thrust direction, :func:`force_direction` -- the corrected
  (3.57); the printed (3.57) (:func:`seed_force_direction_357`) lacks the factor 2 of its
  ``q1 q2`` and ``q1 q3`` terms (seed-notes P8);
* (3.58) ``w_Bd = 2 J(q_d) q_d'`` is ``2 vec(q_d* (x) q_d')``, :func:`body_rates_358`.

Two routes from a desired force ``f_d`` to a desired attitude:

* the **Euler route** (3.47)-(3.50), :func:`euler_attitude`: ``psi = atan2(f_y, f_x)``,
  ``theta = -atan2(f_z, f_x cos psi + f_y sin psi)``, roll prescribed.  It raises
  :class:`~uavgames.errors.SingularAttitudeError` where ``|theta| >= pi/2 - tol``: thrust vertical,
  which for a body-x thrust is *hover* (seed-notes P9).  Solving the seed's (3.57) with its ZYX roll
  equation gives this same quaternion (P10), so that route is singular at the same place;
* the **quaternion route**, :func:`desired_attitude`: the shortest arc from a chart axis ``c`` to
  the thrust direction ``b = f_d / |f_d|``, composed with a fixed attitude ``q_c`` (``R(q_c) e1 = c``)
  and a roll about body x: ``q_d = arc(c -> b) (x) q_c (x) q_x(roll)``.  Smooth everywhere except at
  ``b = -c``; with ``c = +z`` (default: the hover direction) that is thrust straight down, which
  needs a downward acceleration above g.  No choice removes the singularity everywhere: body x
  alone does not fix an attitude, and no continuous choice of the roll about it exists on the whole
  sphere of directions (hairy-ball theorem).  Rates and their derivative are analytic, from
  ``f_d``, ``f_d'``, ``f_d''``.

The torque :func:`attitude_torque` is the dynamic inversion (3.59) plus attitude and rate feedback;
with zero tracking error it equals (3.59) exactly.  All functions broadcast over leading axes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavgames.core.arrays import readonly
from uavgames.errors import NotFiniteError, NotPositiveDefiniteError, ParameterError, ShapeError, SingularAttitudeError

__all__ = [
    "NAMES",
    "N_STATE",
    "OMEGA",
    "POS",
    "QUAT",
    "VEL",
    "AttitudeGains",
    "DesiredAttitude",
    "ForceFloor",
    "J_matrix",
    "RigidBody",
    "ThrustChart",
    "attitude_torque",
    "axis_quat",
    "body_rates_358",
    "cross",
    "desired_attitude",
    "euler_attitude",
    "euler_route_quaternion",
    "force_direction",
    "quat_conj",
    "quat_mul",
    "quat_rate",
    "quat_rotate",
    "quaternion_route",
    "rigid_derivative",
    "seed_force_direction_357",
    "seed_roll_357",
    "seed_torque_359",
    "unit_jet",
]

#: The named state of one rigid-body player, ``(..., N_STATE)``; no literal indices elsewhere.
POS = slice(0, 3)  #: position xi in the Earth frame (z up) [m]
VEL = slice(3, 6)  #: velocity v = xi' in the Earth frame [m/s]
QUAT = slice(6, 10)  #: unit quaternion q (Hamilton, scalar first, body -> Earth)
OMEGA = slice(10, 13)  #: body rates w_B [rad/s]
N_STATE = 13
NAMES = ("x", "y", "z", "vx", "vy", "vz", "q0", "q1", "q2", "q3", "p", "q", "r")

#: The Euler route is singular where ``|theta| >= pi/2 - EULER_TOL`` (chapter 2 uses the same margin).
EULER_TOL = 1e-3
#: The quaternion route is singular where ``1 + c.b <= ANTIPODE_TOL`` (thrust opposite the chart axis).
ANTIPODE_TOL = 1e-9


# -- quaternion algebra ----------------------------------------------------------------------------
def cross(a: NDArray, b: NDArray) -> NDArray:
    """``a x b`` over the last axis (3); ``np.cross`` costs ~50 us per call on small arrays, this ~5 us."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def quat_mul(a: NDArray, b: NDArray) -> NDArray:
    """Hamilton product ``a (x) b`` of ``(..., 4)`` arrays (scalar first)."""
    a0, a1, a2, a3 = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    b0, b1, b2, b3 = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack([a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3, a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
                     a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1, a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0], axis=-1)


def quat_conj(q: NDArray) -> NDArray:
    """Conjugate ``[q0, -q_v]``."""
    return np.concatenate([q[..., :1], -q[..., 1:]], axis=-1)


def quat_rotate(q: NDArray, v: NDArray) -> NDArray:
    """``q (x) (0, v) (x) q*`` for a unit ``q``: body vector -> Earth vector."""
    q0, qv = q[..., :1], q[..., 1:]
    t = 2.0 * cross(qv, v)
    return v + q0 * t + cross(qv, t)


def quat_rate(q: NDArray, w: NDArray) -> NDArray:
    """(3.54): ``q' = 1/2 J(q)' w_B = 1/2 q (x) (0, w_B)`` with body rates ``w_B``."""
    return 0.5 * quat_mul(q, np.concatenate([np.zeros_like(w[..., :1]), w], axis=-1))


def axis_quat(axis: int, angle: ArrayLike) -> NDArray:
    """Rotation by ``angle`` about Earth/body axis ``axis`` (0 = x, 1 = y, 2 = z), ``(..., 4)``."""
    angle = np.asarray(angle, dtype=float)
    out = np.zeros(angle.shape + (4,))
    out[..., 0] = np.cos(0.5 * angle)
    out[..., 1 + axis] = np.sin(0.5 * angle)
    return out


def J_matrix(q: NDArray) -> NDArray:
    """(3.55): ``J(q) = [-q_v, S(q_v) + q0 I]``, ``(..., 3, 4)``, with the seed's ``S`` (``S(a) b = b x a``)."""
    q0, q1, q2, q3 = (q[..., i] for i in range(4))
    S = np.zeros(q.shape[:-1] + (3, 3))
    S[..., 0, 1], S[..., 0, 2], S[..., 1, 2] = q3, -q2, q1
    S[..., 1, 0], S[..., 2, 0], S[..., 2, 1] = -q3, q2, -q1
    return np.concatenate([-q[..., 1:, None], S + q0[..., None, None] * np.eye(3)], axis=-1)


def body_rates_358(q: NDArray, q_dot: NDArray) -> NDArray:
    """(3.58): ``w_B = 2 J(q) q'`` (body rates of an attitude moving at ``q'``)."""
    return 2.0 * np.einsum("...ij,...j->...i", J_matrix(q), q_dot)


def force_direction(q: NDArray) -> NDArray:
    """Corrected (3.57)/(3.56): ``N'(q) e1 = [1 - 2(q2^2 + q3^2), 2(q1 q2 + q0 q3), 2(q1 q3 - q0 q2)]``."""
    q0, q1, q2, q3 = (q[..., i] for i in range(4))
    return np.stack([1.0 - 2.0 * (q2 * q2 + q3 * q3), 2.0 * (q1 * q2 + q0 * q3), 2.0 * (q1 * q3 - q0 * q2)], axis=-1)


def seed_force_direction_357(q: NDArray) -> NDArray:
    """(3.57) as printed: ``[1 + 2(-q2^2 - q3^2), 2 q0 q3 + q1 q2, -2 q0 q2 + q1 q3]`` (kept to show P8)."""
    q0, q1, q2, q3 = (q[..., i] for i in range(4))
    return np.stack([1.0 - 2.0 * (q2 * q2 + q3 * q3), 2.0 * q0 * q3 + q1 * q2, -2.0 * q0 * q2 + q1 * q3], axis=-1)


def seed_roll_357(q: NDArray) -> NDArray:
    """The roll equation under (3.57): ``phi = atan2(2(q0 q1 + q2 q3), 1 - 2(q1^2 + q2^2))`` (ZYX roll)."""
    q0, q1, q2, q3 = (q[..., i] for i in range(4))
    return np.arctan2(2.0 * (q0 * q1 + q2 * q3), 1.0 - 2.0 * (q1 * q1 + q2 * q2))


def unit_jet(u: NDArray, u1: NDArray, u2: NDArray) -> tuple[NDArray, ...]:
    """Norm and direction of a moving vector with two time derivatives.

    ``n = |u|``, ``e = u / n`` and ``n', n'', e', e''`` from ``u, u', u''`` (``(..., k)``):
    ``n' = e.u'``, ``n'' = (|u'|^2 + u.u'' - n'^2) / n``, ``e' = (u' - n' e) / n``,
    ``e'' = (u'' - n'' e - 2 n' e') / n``.  Returns ``(n, n1, e, e1, e2)``; ``n = 0`` gives inf/NaN.
    """
    n = np.linalg.norm(u, axis=-1, keepdims=True)
    e = u / n
    n1 = np.sum(e * u1, axis=-1, keepdims=True)
    n2 = (np.sum(u1 * u1, axis=-1, keepdims=True) + np.sum(u * u2, axis=-1, keepdims=True) - n1 * n1) / n
    e1 = (u1 - n1 * e) / n
    e2 = (u2 - n2 * e - 2.0 * n1 * e1) / n
    return n[..., 0], n1[..., 0], e, e1, e2


# -- desired attitude ------------------------------------------------------------------------------
def _vector(a: ArrayLike, name: str) -> NDArray:
    arr = np.asarray(a, dtype=float)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise ShapeError(f"{name} must have shape (..., 3), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise NotFiniteError(f"{name} contains NaN or infinity")
    return arr


@dataclass(frozen=True, eq=False)
class ThrustChart:
    """Which attitude the quaternion route assigns to a thrust direction (see the module docstring).

    Attributes
    ----------
    axis : (3,) tuple
        The chart axis ``c`` (normalised); thrust along ``-c`` is the one singular direction.
        Default ``+z``: the chart is centred on hover.
    roll : float
        Rotation about body x added to every desired attitude [rad].
    """

    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    roll: float = 0.0

    def __post_init__(self) -> None:
        c = _vector(self.axis, "chart axis")
        if c.shape != (3,) or np.linalg.norm(c) == 0.0:
            raise ParameterError(f"chart axis must be a non-zero 3-vector, got {self.axis!r}")
        if not np.isfinite(self.roll):
            raise ParameterError(f"chart roll must be finite, got {self.roll!r}")

    @property
    def c(self) -> NDArray:
        """Unit chart axis."""
        c = np.asarray(self.axis, dtype=float)
        return c / np.linalg.norm(c)

    @property
    def base(self) -> NDArray:
        """``q_c (x) q_x(roll)``: an attitude with body x along ``c``; the route's constant right factor."""
        c = self.c
        if c[0] <= -1.0 + 1e-12:  # c = -e1: the shortest arc from e1 is undefined, turn about z
            q_c = axis_quat(2, np.pi)
        else:
            u = np.concatenate([[1.0 + c[0]], cross(np.array([1.0, 0.0, 0.0]), c)])
            q_c = u / np.linalg.norm(u)
        return quat_mul(q_c, axis_quat(0, self.roll))


@dataclass(frozen=True)
class ForceFloor:
    """Keep the desired force's component along the chart axis above a floor, smoothly (seed-notes P11).

    A thrust ``mu >= 0`` along body x can point opposite ``c`` only by flipping the body, and where
    ``f_d`` (3.7) passes near zero its direction swings by up to 180 degrees in ``|f_d|_min / |f_d'|``
    seconds.  The shaped force replaces ``u = c.f_d`` by ``phi(u) = floor + s softplus((u - floor) / s)``:

        f_c = f_d + (phi(u) - u) c,   phi(u) >= floor > 0,   phi(u) - u = s log(1 + e^-(u - floor)/s)

    so ``|f_c| >= floor``, ``b`` stays in the open hemisphere around ``c`` (the quaternion route is never
    singular) and ``f_c = f_d`` to ``s e^-(u - floor)/s`` where ``u`` is well above the floor (hover, the
    default: 1.5e-7 N).  What is lost is the part of a downward acceleration beyond ``g - floor/m``.
    ``floor`` and ``softness`` are fractions of ``m g``.
    """

    floor: float = 0.25
    softness: float = 0.05

    def __post_init__(self) -> None:
        for name in ("floor", "softness"):
            v = getattr(self, name)
            if isinstance(v, bool) or not np.isfinite(v) or v <= 0.0:
                raise ParameterError(f"ForceFloor.{name} must be a positive finite fraction of m g, got {v!r}")

    def apply(self, c: NDArray, weight: float, f: NDArray, f1: NDArray | None = None,
              f2: NDArray | None = None) -> tuple[NDArray, ...]:
        """Shaped ``(f_c, f_c', f_c'')`` of ``(f_d, f_d', f_d'')`` (as many as given), chart axis ``c``, ``m g`` [N]."""
        lo, s = self.floor * weight, self.softness * weight
        u = np.sum(f * c, axis=-1, keepdims=True)
        z = (u - lo) / s
        out = [f + s * (np.maximum(-z, 0.0) + np.log1p(np.exp(-np.abs(z)))) * c]  # phi(u) - u = s softplus(-z)
        sig = 0.5 * (1.0 + np.tanh(0.5 * z))  # phi'(u)
        if f1 is not None:
            u1 = np.sum(f1 * c, axis=-1, keepdims=True)
            out.append(f1 + (sig - 1.0) * u1 * c)
            if f2 is not None:
                u2 = np.sum(f2 * c, axis=-1, keepdims=True)
                out.append(f2 + (sig * (1.0 - sig) / s * u1 * u1 + (sig - 1.0) * u2) * c)
        return tuple(out)


@dataclass(frozen=True, eq=False)
class DesiredAttitude:
    """Thrust and attitude that realise a desired force, with the rates that follow it.

    Attributes
    ----------
    thrust : (...,) array
        ``mu_d = |f_d|`` (3.50) [N].
    q : (..., 4) array
        Desired unit quaternion ``q_d`` (body x along ``f_d``).
    w, w_dot : (..., 3) arrays
        Desired body rates ``w_Bd`` (3.58) and their time derivative, in the desired body frame.
    """

    thrust: NDArray
    q: NDArray
    w: NDArray
    w_dot: NDArray


def quaternion_route(f: NDArray, f1: NDArray, f2: NDArray, chart: ThrustChart) -> tuple[DesiredAttitude, NDArray]:
    """The quaternion route without checks: returns the attitude and a mask of rows where it is defined.

    Rows with ``f = 0`` or ``1 + c.b <= ANTIPODE_TOL`` hold NaN in the attitude (the simulator
    freezes such games); :func:`desired_attitude` is the checked public form.
    """
    c = chart.c
    with np.errstate(divide="ignore", invalid="ignore"):
        mu, _, b, b1, b2 = unit_jet(f, f1, f2)
        cb = np.sum(b * c, axis=-1)
        ok = np.isfinite(cb) & (1.0 + cb > ANTIPODE_TOL)
        u = np.concatenate([1.0 + cb[..., None], cross(c, b)], axis=-1)
        u1 = np.concatenate([np.sum(b1 * c, axis=-1, keepdims=True), cross(c, b1)], axis=-1)
        u2 = np.concatenate([np.sum(b2 * c, axis=-1, keepdims=True), cross(c, b2)], axis=-1)
        _, _, qa, qa1, qa2 = unit_jet(u, u1, u2)
    base = np.broadcast_to(chart.base, qa.shape)
    q, q1, q2 = quat_mul(qa, base), quat_mul(qa1, base), quat_mul(qa2, base)
    qc = quat_conj(q)
    w = 2.0 * quat_mul(qc, q1)[..., 1:]  # (3.58): 2 J(q_d) q_d'
    w_dot = 2.0 * quat_mul(qc, q2)[..., 1:]  # d/dt of (3.58): the q_d'* (x) q_d' term has no vector part
    return DesiredAttitude(mu, q, w, w_dot), ok


def desired_attitude(f: ArrayLike, f_dot: ArrayLike | None = None, f_ddot: ArrayLike | None = None,
                     chart: ThrustChart = ThrustChart()) -> DesiredAttitude:
    """Quaternion route: thrust ``|f_d|`` and attitude with body x along ``f_d``, analytic rates.

    Parameters
    ----------
    f, f_dot, f_ddot : (..., 3) array_like
        Desired force ``f_d`` (3.7) in the Earth frame [N] and its first two time derivatives
        (zeros when omitted: then ``w`` and ``w_dot`` are zero).
    chart : ThrustChart
        Chart axis and roll.

    Raises
    ------
    SingularAttitudeError
        ``f_d = 0`` (no direction) or ``f_d`` opposite the chart axis (``1 + c.b <= 1e-9``).
    """
    f = _vector(f, "f_d")
    f1 = np.zeros_like(f) if f_dot is None else _vector(f_dot, "f_d'")
    f2 = np.zeros_like(f) if f_ddot is None else _vector(f_ddot, "f_d''")
    f, f1, f2 = np.broadcast_arrays(f, f1, f2)
    out, ok = quaternion_route(f, f1, f2, chart)
    if not np.all(ok):
        bad = np.asarray(f)[~ok][0]
        raise SingularAttitudeError(
            f"the desired force {bad.tolist()} N is zero or points opposite the chart axis {chart.c.tolist()}: the "
            f"quaternion route (shortest arc from that axis) is singular there; choose another ThrustChart axis")
    return out


def euler_attitude(f: ArrayLike, roll: ArrayLike = 0.0, *, tol: float = EULER_TOL) -> tuple[NDArray, NDArray]:
    """Euler route (3.47)-(3.50): ``mu_d`` and ``eta_d = (phi_d, theta_d, psi_d)`` with body x along ``f_d``.

    ``psi_d = atan2(f_y, f_x)`` (3.49), ``theta_d = -atan2(f_z, f_x cos psi_d + f_y sin psi_d)`` (3.48),
    ``mu_d = |f_d|`` (3.50); the seed's ``tan^-1`` of a quotient loses the quadrant (P9).  ``phi_d = roll``.

    Raises
    ------
    SingularAttitudeError
        ``|theta_d| >= pi/2 - tol``: the force is vertical (for a body-x thrust: hover, and thrust
        straight down), roll and yaw are not separable (gimbal lock) and ``psi_d`` is undefined.
    """
    f = _vector(f, "f_d")
    mu = np.linalg.norm(f, axis=-1)
    horiz = np.hypot(f[..., 0], f[..., 1])
    singular = horiz <= np.sin(tol) * mu
    if np.any(singular) or np.any(mu == 0.0):
        bad = f[singular | (mu == 0.0)][0]
        raise SingularAttitudeError(
            f"the desired force {bad.tolist()} N is within {tol:g} rad of vertical: with thrust along body x the "
            f"Euler route (3.48)-(3.49) has |theta_d| = pi/2 (gimbal lock, psi_d undefined); use the quaternion "
            f"route desired_attitude")
    psi = np.arctan2(f[..., 1], f[..., 0])
    theta = -np.arctan2(f[..., 2], horiz)
    phi = np.broadcast_to(np.asarray(roll, dtype=float), psi.shape)
    return mu, np.stack([phi, theta, psi], axis=-1)


def euler_route_quaternion(f: ArrayLike, roll: ArrayLike = 0.0, *, tol: float = EULER_TOL) -> NDArray:
    """``q_z(psi_d) (x) q_y(theta_d) (x) q_x(phi_d)`` of :func:`euler_attitude`; also the solution of the
    corrected (3.57) with its roll equation (seed-notes P10).  Raises where :func:`euler_attitude` does."""
    _, eta = euler_attitude(f, roll, tol=tol)
    return quat_mul(quat_mul(axis_quat(2, eta[..., 2]), axis_quat(1, eta[..., 1])), axis_quat(0, eta[..., 0]))


# -- torque ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class AttitudeGains:
    """Attitude-error feedback added to the inversion (3.59): ``w~' = -k_w w~ - k_q sgn(q_e0) q_ev``.

    Linearised, the rotation-vector error obeys ``th'' + k_w th' + (k_q / 2) th = 0``: natural
    frequency ``omega_n`` [rad/s], damping ``zeta``.  ``omega_n = 0`` is the pure inversion (3.59).
    """

    omega_n: float = 20.0
    zeta: float = 1.0

    def __post_init__(self) -> None:
        for name in ("omega_n", "zeta"):
            v = getattr(self, name)
            if isinstance(v, bool) or not np.isfinite(v) or v < 0.0:
                raise ParameterError(f"AttitudeGains.{name} must be a finite number >= 0, got {v!r}")

    @property
    def k_w(self) -> float:
        return 2.0 * self.zeta * self.omega_n

    @property
    def k_q(self) -> float:
        return 2.0 * self.omega_n ** 2


def attitude_torque(q: NDArray, w: NDArray, desired: DesiredAttitude, inertia: NDArray,
                    gains: AttitudeGains = AttitudeGains()) -> NDArray:
    """Body torque: dynamic inversion (3.59) of Euler's equation (3.2) plus attitude-error feedback.

    With ``q_e = q_d* (x) q`` (body -> desired body), ``R_e`` its matrix, ``w_r = R_e' w_d`` and
    ``w~ = w - w_r``:

        tau = w x I w + I (R_e' w_d' - w~ x w_r) - I (k_w w~ + k_q sgn(q_e0) q_ev)

    so that ``w~' = -k_w w~ - k_q sgn(q_e0) q_ev`` and ``V = 2 k_q (1 - |q_e0|) + |w~|^2 / 2`` has
    ``V' = -k_w |w~|^2``.  At zero error (``q = q_d``, ``w = w_d``) this is (3.59),
    ``I w_d' - S(w_d) I w_d``.  Without feedback (``omega_n = 0``) the error obeys ``w~' = 0``: the
    inversion alone is a feedforward; an initial rate error never decays, the attitude error then grows
    linearly and an initial attitude error stays (``tests/pursuit/test_rigid.py``).  The literal (3.59),
    :func:`seed_torque_359`, has no error term either.
    """
    qe = quat_mul(quat_conj(desired.q), q)
    qe_c = quat_conj(qe)
    w_r = quat_rotate(qe_c, desired.w)
    w_r_dot = quat_rotate(qe_c, desired.w_dot)
    err = w - w_r
    sgn = np.where(qe[..., :1] >= 0.0, 1.0, -1.0)
    Iw = np.einsum("ij,...j->...i", inertia, w)
    acc = w_r_dot - cross(err, w_r) - gains.k_w * err - gains.k_q * sgn * qe[..., 1:]
    return cross(w, Iw) + np.einsum("ij,...j->...i", inertia, acc)


def seed_torque_359(desired: DesiredAttitude, inertia: NDArray) -> NDArray:
    """(3.59) as printed: ``tau = I w_d' - S(w_d) I w_d = I w_d' + w_d x I w_d`` (no feedback)."""
    Iw = np.einsum("ij,...j->...i", inertia, desired.w)
    return np.einsum("ij,...j->...i", inertia, desired.w_dot) + cross(desired.w, Iw)


# -- the rigid body (3.1)-(3.2) -------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class RigidBody:
    """Mass [kg], inertia ``I_B`` (3x3, symmetric positive definite) [kg m^2], gravity [m/s^2].

    Defaults are the seed's section 3.6: ``m = 1``, ``I_B = I_3``, ``g = 9.81``.
    """

    mass: float = 1.0
    inertia: NDArray = field(default_factory=lambda: np.eye(3))
    g: float = 9.81
    inertia_inv: NDArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if isinstance(self.mass, bool) or not np.isfinite(self.mass) or self.mass <= 0.0:
            raise ParameterError(f"mass must be a positive finite number [kg], got {self.mass!r}")
        if isinstance(self.g, bool) or not np.isfinite(self.g) or self.g < 0.0:
            raise ParameterError(f"g must be a finite number >= 0 [m/s^2], got {self.g!r}")
        inertia = np.asarray(self.inertia, dtype=float)
        if inertia.shape != (3, 3):
            raise ShapeError(f"inertia must be (3, 3), got {inertia.shape}")
        if not np.all(np.isfinite(inertia)):
            raise NotFiniteError("inertia contains NaN or infinity")
        if not np.allclose(inertia, inertia.T, rtol=0.0, atol=1e-12 * np.max(np.abs(inertia))) or \
                np.min(np.linalg.eigvalsh(0.5 * (inertia + inertia.T))) <= 0.0:
            raise NotPositiveDefiniteError(f"inertia must be symmetric positive definite, got {inertia.tolist()}")
        object.__setattr__(self, "inertia", readonly(inertia))
        object.__setattr__(self, "inertia_inv", readonly(np.linalg.inv(inertia)))


def rigid_derivative(x: NDArray, thrust: NDArray, torque: NDArray, body: RigidBody) -> NDArray:
    """Time derivative of ``(..., N_STATE)`` states under body-x thrust ``(...,)`` [N] and torque ``(..., 3)`` [N m]."""
    q, w = x[..., QUAT], x[..., OMEGA]
    dx = np.empty_like(x)
    dx[..., POS] = x[..., VEL]
    dx[..., VEL] = (thrust[..., None] / body.mass) * force_direction(q) - body.g * np.array([0.0, 0.0, 1.0])
    dx[..., QUAT] = quat_rate(q, w)
    Iw = np.einsum("ij,...j->...i", body.inertia, w)
    dx[..., OMEGA] = np.einsum("ij,...j->...i", body.inertia_inv, torque - cross(w, Iw))
    return dx
