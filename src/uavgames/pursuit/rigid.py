"""Rigid-body players (seed (3.1)-(3.8), (3.47)-(3.59)) tracking the Nash velocities of the exact game.

Each player is the rigid body of :mod:`uavgames.pursuit.attitude` (thrust along body x, state slices
``POS``, ``VEL``, ``QUAT``, ``OMEGA``, ``N_STATE = 13``); a batch of ``G`` games is ``(G, 2, N_STATE)``,
rows ``PURSUER`` and ``EVADER``.

Control of each player (:class:`RigidLoop`), at every RK4 stage:

1. set-point ``v_d = pi(delta)``, the Nash velocity of :class:`~uavgames.pursuit.value.ExactValue`
   at the *actual* ``delta = xi_p - xi_e``, and its exact time derivatives by the chain rule,
   ``v_d' = pi_delta delta'`` (per axis, the policy separates), ``v_d''``, ``v_d'''`` with
   ``delta' = v_p - v_e`` and ``delta''``, ``delta'''`` from the players' actual accelerations
   (:func:`uavgames.pursuit.jet.nash_velocity_jet`);
2. desired force (3.7) ``f_d = m (v_d' + K (v_d - v) + g e3)`` and its derivatives, then (default)
   the :class:`~uavgames.pursuit.attitude.ForceFloor`: a thrust ``>= 0`` along body x cannot push
   down without turning the body over, and where ``f_d`` passes near zero the turn is arbitrarily
   fast (seed-notes P11); ``floor=None`` keeps the seed's ``f_d``;
3. thrust ``mu = |f_c|`` (3.50) and desired attitude, rates and rate derivative by the quaternion
   route (:func:`uavgames.pursuit.attitude.desired_attitude`);
4. torque: inversion (3.59) plus attitude feedback (:func:`uavgames.pursuit.attitude.attitude_torque`).

With a start on the desired attitude and rates (the default "aligned" start) the force error
``f~`` of (3.8) is only what the floor removes: where it is inactive ``delta_v(t) = delta_v(0) exp(-K t)``
to RK4 error (1.4e-6 relative at dt = 10 ms), and in general (3.8) holds with that ``f~``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavgames.core.arrays import readonly
from uavgames.errors import (
    BudgetError,
    GameError,
    NotFiniteError,
    NotPositiveDefiniteError,
    ParameterError,
    ShapeError,
    SingularAttitudeError,
)
from uavgames.pursuit.attitude import (
    N_STATE,
    OMEGA,
    POS,
    QUAT,
    VEL,
    AttitudeGains,
    DesiredAttitude,
    ForceFloor,
    RigidBody,
    ThrustChart,
    attitude_torque,
    cross,
    force_direction,
    quat_rotate,
    quaternion_route,
    rigid_derivative,
)
from uavgames.pursuit.game import PursuitGame
from uavgames.pursuit.jet import EVADER, PURSUER, nash_velocity_jet
from uavgames.pursuit.kinematic import MAX_STORED_BYTES, GameExit
from uavgames.pursuit.value import ExactValue
from uavgames.sim.integrate import rk4_step

__all__ = [
    "DEFAULT_FLOOR",
    "EVADER",
    "N_STATE",
    "OMEGA",
    "POS",
    "PURSUER",
    "QUAT",
    "VEL",
    "RigidBody",
    "RigidCommands",
    "RigidLoop",
    "RigidResult",
    "rigid_derivative",
    "simulate_rigid",
]


#: the default shaping of the desired force (floor m g / 4 along the chart axis, softness m g / 20)
DEFAULT_FLOOR = ForceFloor()
E1 = np.array([1.0, 0.0, 0.0])
E3 = np.array([0.0, 0.0, 1.0])
# -- the closed loop -------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class RigidCommands:
    """What :meth:`RigidLoop.commands` computes for ``(..., 2, N_STATE)`` states (player axis second to last).

    Attributes
    ----------
    thrust : (..., 2) array
        ``mu = |f_c|`` (3.50) [N] along body x, ``f_c`` the desired force after the :class:`ForceFloor`
        (``f_c = f_d`` without one).
    torque : (..., 2, 3) array
        Body torque [N m].
    v_desired, f_desired : (..., 2, 3) arrays
        Velocity set-point ``v_d`` (Nash, or the evader's constant) [m/s] and desired force ``f_d`` (3.7) [N].
    q_desired, w_desired : (..., 2, 4), (..., 2, 3) arrays
        Desired attitude and body rates (3.58).
    defined : (...,) bool array
        False where the desired attitude is undefined (``f_d = 0`` or opposite the chart axis) or
        the state is not finite; those rows hold NaN.
    """

    thrust: NDArray
    torque: NDArray
    v_desired: NDArray
    f_desired: NDArray
    q_desired: NDArray
    w_desired: NDArray
    defined: NDArray


def _gain(K: ArrayLike) -> NDArray:
    k = np.broadcast_to(np.asarray(K, dtype=float), (3,))
    if not np.all(np.isfinite(k)) or np.any(k <= 0.0):
        raise NotPositiveDefiniteError(f"the backstepping gain K (3.7) must be positive (a scalar or 3 diagonal "
                                       f"entries), got {np.asarray(K).tolist()}")
    return readonly(k)


@dataclass(frozen=True, eq=False)
class RigidLoop:
    """Both players' velocity tracker (3.5)-(3.8) and attitude loop (3.47)-(3.59) around the exact game.

    Build with :meth:`build`.  ``evader_velocity`` (3,) replaces the evader's Nash set-point by a
    constant velocity (derivatives zero), e.g. the fleeing evader of kind ``pursuit``.
    """

    value: ExactValue
    body: RigidBody
    K: NDArray
    gains: AttitudeGains
    chart: ThrustChart
    floor: ForceFloor | None
    evader_velocity: NDArray | None = None

    def _shape(self, *f: NDArray) -> tuple[NDArray, ...]:
        """The desired force and its derivatives after the :class:`ForceFloor` (unchanged without one)."""
        if self.floor is None:
            return f
        return self.floor.apply(self.chart.c, self.body.mass * self.body.g, *f)

    @classmethod
    def build(cls, game: PursuitGame | ExactValue, *, K: ArrayLike = 5.0, body: RigidBody | None = None,
              gains: AttitudeGains | None = None, chart: ThrustChart | None = None,
              floor: ForceFloor | None = DEFAULT_FLOOR, evader_velocity: ArrayLike | None = None) -> RigidLoop:
        """Validate; a :class:`PursuitGame` is solved by :meth:`ExactValue.of_game` (GameError if Theorem 2 fails)."""
        value = game if isinstance(game, ExactValue) else ExactValue.of_game(game)
        if value.game.n != 3:
            raise ShapeError(f"rigid-body players need a game in 3 axes, got {value.game.n}")
        ve = None
        if evader_velocity is not None:
            ve = np.asarray(evader_velocity, dtype=float)
            if ve.shape != (3,) or not np.all(np.isfinite(ve)):
                raise ShapeError(f"evader_velocity must be a finite (3,) vector [m/s], got {ve.tolist()}")
            ve = readonly(ve)
        if floor is not None and not isinstance(floor, ForceFloor):
            raise ParameterError(f"floor must be a ForceFloor or None (the seed's unshaped f_d), got {floor!r}")
        return cls(value, body or RigidBody(), _gain(K), gains or AttitudeGains(), chart or ThrustChart(), floor, ve)

    def _set_points(self, delta: NDArray) -> NDArray:
        jet = nash_velocity_jet(self.value, delta)
        if self.evader_velocity is not None:
            jet[0, ..., EVADER, :] = self.evader_velocity
            jet[1:, ..., EVADER, :] = 0.0
        return jet

    def _evaluate(self, x: NDArray) -> tuple[RigidCommands, DesiredAttitude]:
        finite = np.all(np.isfinite(x), axis=(-2, -1))
        safe = np.where(finite[..., None, None], x, _rest_state())
        pos, v, q, w = safe[..., POS], safe[..., VEL], safe[..., QUAT], safe[..., OMEGA]
        m, g, K = self.body.mass, self.body.g, self.K
        d1 = (v[..., PURSUER, :] - v[..., EVADER, :])[..., None, :]
        jet = self._set_points(pos[..., PURSUER, :] - pos[..., EVADER, :])
        vd1 = jet[1] * d1
        fd = m * (vd1 + K * (jet[0] - v) + g * E3)
        shape = self._shape
        with np.errstate(divide="ignore", invalid="ignore"):
            fc = shape(fd)[0]
            mu = np.linalg.norm(fc, axis=-1)
            bx = force_direction(q)  # body x in the Earth frame
            a = (mu[..., None] / m) * bx - g * E3
            d2 = (a[..., PURSUER, :] - a[..., EVADER, :])[..., None, :]
            vd2 = jet[2] * d1 * d1 + jet[1] * d2
            fd1 = m * (vd2 + K * (vd1 - a))
            fc1 = shape(fd, fd1)[1]
            mu1 = np.sum(fc * fc1, axis=-1) / mu
            a1 = (mu1[..., None] * bx + mu[..., None] * quat_rotate(q, cross(w, E1))) / m
            d3 = (a1[..., PURSUER, :] - a1[..., EVADER, :])[..., None, :]
            vd3 = jet[3] * d1 ** 3 + 3.0 * jet[2] * d1 * d2 + jet[1] * d3
            fd2 = m * (vd3 + K * (vd2 - a1))
            des, ok = quaternion_route(fc, fc1, shape(fd, fd1, fd2)[2], self.chart)
            tau = attitude_torque(q, w, des, self.body.inertia, self.gains)
        defined = finite & np.all(ok, axis=-1) & np.all(np.isfinite(tau), axis=(-2, -1))
        cmd = RigidCommands(des.thrust, tau, jet[0], fd, des.q, des.w, defined)
        nan = ~defined
        for arr in (cmd.thrust, cmd.torque, cmd.v_desired, cmd.f_desired, cmd.q_desired, cmd.w_desired):
            arr[nan] = np.nan
        return cmd, des

    def commands(self, x: ArrayLike) -> RigidCommands:
        """Commands for states ``(..., 2, N_STATE)`` (rows ``PURSUER``, ``EVADER``)."""
        x = _states(x)
        return self._evaluate(x)[0]

    def derivative(self, x: NDArray) -> NDArray:
        """Closed-loop ``x'`` of ``(..., 2, N_STATE)`` states (NaN rows where the commands are undefined)."""
        cmd = self._evaluate(x)[0]
        return rigid_derivative(x, cmd.thrust, cmd.torque, self.body)

    def aligned_start(self, xi_p0: ArrayLike, xi_e0: ArrayLike, v_p0: ArrayLike = 0.0,
                      v_e0: ArrayLike = 0.0) -> NDArray:
        """``(G, 2, N_STATE)`` start on the desired attitude and body rates (so ``f~ = 0`` in (3.8)).

        ``q_d`` depends on the translational state only and ``w_d`` on it and ``q``: two passes.

        Raises
        ------
        SingularAttitudeError
            The desired attitude is undefined at the start (``f_d = 0`` or opposite the chart axis).
        """
        xp = np.atleast_2d(np.asarray(xi_p0, dtype=float))
        xe = np.atleast_2d(np.asarray(xi_e0, dtype=float))
        if xp.shape != xe.shape or xp.ndim != 2 or xp.shape[-1] != 3:
            raise ShapeError(f"start positions must be (G, 3) arrays of the same shape, got {xp.shape} and {xe.shape}")
        x = np.zeros((xp.shape[0], 2, N_STATE))
        x[:, PURSUER, POS], x[:, EVADER, POS] = xp, xe
        x[:, PURSUER, VEL], x[:, EVADER, VEL] = np.broadcast_to(v_p0, xp.shape), np.broadcast_to(v_e0, xp.shape)
        x[..., QUAT.start] = 1.0
        x = _states(x)
        for part in (QUAT, OMEGA):
            cmd, des = self._evaluate(x)
            _require_defined(cmd, "the start")
            x[..., part] = des.q if part == QUAT else des.w
        return x


def _require_defined(cmd: RigidCommands, where: str) -> None:
    if not np.all(cmd.defined):
        i = int(np.argmax(~cmd.defined))
        raise SingularAttitudeError(
            f"game {i}: the desired attitude is undefined at {where} (desired forces {cmd.f_desired[i].tolist()} N: "
            f"zero, or opposite the chart axis of the quaternion route); change the start or the ThrustChart axis")


def _rest_state() -> NDArray:
    """At the origin, at rest, identity attitude (stands in for non-finite rows)."""
    x = np.zeros(N_STATE)
    x[QUAT.start] = 1.0
    return x


def _states(x: ArrayLike) -> NDArray:
    x = np.array(x, dtype=float)
    if x.ndim < 2 or x.shape[-2:] != (2, N_STATE):
        raise ShapeError(f"states must have shape (..., 2, {N_STATE}) (pursuer, evader), got {x.shape}")
    if not np.all(np.isfinite(x)):
        raise NotFiniteError("states contain NaN or infinity")
    n = np.linalg.norm(x[..., QUAT], axis=-1, keepdims=True)
    if np.any(n == 0.0):
        raise ParameterError("a quaternion of the states is zero; pass unit quaternions (body -> Earth)")
    x[..., QUAT] /= n
    return x


# -- simulation ------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class RigidResult:
    """Trajectories of ``G`` rigid-body games, with the attribute names of
    :class:`~uavgames.pursuit.kinematic.KinematicResult` where they mean the same (``t``, ``xi_p``,
    ``xi_e``, ``v_p``, ``v_e``, ``delta``, exits, capture).

    After a game ends its stored state and commands stay at their last values.

    Attributes
    ----------
    t : (K,) array
        Sample times [s].
    states : (K, G, 2, N_STATE) array
        Both players' states (rows ``PURSUER``, ``EVADER``; named slices ``POS``, ``VEL``, ``QUAT``, ``OMEGA``).
    thrust, torque : (K, G, 2), (K, G, 2, 3) arrays
        Commands: thrust along body x [N], body torque [N m].
    v_desired, f_desired, q_desired : (K, G, 2, 3), (K, G, 2, 3), (K, G, 2, 4) arrays
        Velocity set-point, desired force (3.7), desired attitude.
    exit_reason : tuple of GameExit
    messages : tuple of str
        Per game: what ended it.
    captured, t_capture, t_end, min_distance : (G,) arrays
        As in ``KinematicResult``; ``t_capture`` is ``inf`` without capture.
    states_end : (G, 2, N_STATE) array
        States at ``t_end`` (at capture: the located event state).
    capture_radius, dt : float
    """

    t: NDArray
    states: NDArray
    thrust: NDArray
    torque: NDArray
    v_desired: NDArray
    f_desired: NDArray
    q_desired: NDArray
    exit_reason: tuple[GameExit, ...]
    messages: tuple[str, ...]
    captured: NDArray
    t_capture: NDArray
    t_end: NDArray
    states_end: NDArray
    min_distance: NDArray
    capture_radius: float
    dt: float

    xi_p = property(lambda self: self.states[:, :, PURSUER, POS], doc="pursuer positions (K, G, 3) [m]")
    xi_e = property(lambda self: self.states[:, :, EVADER, POS], doc="evader positions (K, G, 3) [m]")
    v_p = property(lambda self: self.states[:, :, PURSUER, VEL], doc="pursuer velocities (K, G, 3) [m/s]")
    v_e = property(lambda self: self.states[:, :, EVADER, VEL], doc="evader velocities (K, G, 3) [m/s]")
    delta = property(lambda self: self.xi_p - self.xi_e, doc="xi_p - xi_e (3.10), (K, G, 3) [m]")
    xi_p_end = property(lambda self: self.states_end[:, PURSUER, POS], doc="pursuer at t_end (G, 3)")
    xi_e_end = property(lambda self: self.states_end[:, EVADER, POS], doc="evader at t_end (G, 3)")

    @property
    def velocity_error(self) -> NDArray:
        """``|delta_v| = |v_d - v|`` (3.5) per player, ``(K, G, 2)`` [m/s]."""
        return np.linalg.norm(self.v_desired - self.states[..., VEL], axis=-1)

    @property
    def attitude_error(self) -> NDArray:
        """Angle between actual and desired attitude per player, ``(K, G, 2)`` [rad]."""
        dot = np.abs(np.sum(self.q_desired * self.states[..., QUAT], axis=-1))
        return 2.0 * np.arccos(np.minimum(dot, 1.0))


def _check_numbers(**values: float) -> None:
    for name, val in values.items():
        if name == "sample_every":
            if isinstance(val, bool) or int(val) != val or val < 1:
                raise ParameterError(f"sample_every must be an integer >= 1, got {val!r}")
        elif isinstance(val, bool) or not np.isfinite(val) or val <= 0.0:
            raise ParameterError(f"{name} must be a positive finite number, got {val!r}")


def _start(loop: RigidLoop, xi_p0: ArrayLike, xi_e0: ArrayLike, v_p0: ArrayLike, v_e0: ArrayLike) -> NDArray:
    a, b = np.atleast_2d(np.asarray(xi_p0, dtype=float)), np.atleast_2d(np.asarray(xi_e0, dtype=float))
    if a.shape[-1:] == (N_STATE,) and b.shape == a.shape and a.ndim == 2:
        if np.any(np.asarray(v_p0) != 0.0) or np.any(np.asarray(v_e0) != 0.0):
            raise ParameterError("full start states carry their velocities; leave v_p0 and v_e0 at 0")
        return _states(np.stack([a, b], axis=1))
    return loop.aligned_start(a, b, v_p0, v_e0)


def _distance(x: NDArray) -> NDArray:
    return np.linalg.norm(x[..., PURSUER, POS] - x[..., EVADER, POS], axis=-1)


def _hermite_crossing(x0: NDArray, x1: NDArray, h: float, radius: float) -> NDArray:
    """Step fraction where the cubic Hermite interpolant of ``delta`` (values and ``delta' = v_p - v_e`` at
    both ends) enters the capture ball, by bisection to 2^-52.  The interpolant's error is at most
    ``h^4 max|delta''''| / 384``, so the event time is good to that over the closing speed."""
    d0, d1 = x0[:, PURSUER, POS] - x0[:, EVADER, POS], x1[:, PURSUER, POS] - x1[:, EVADER, POS]
    s0 = h * (x0[:, PURSUER, VEL] - x0[:, EVADER, VEL])
    s1 = h * (x1[:, PURSUER, VEL] - x1[:, EVADER, VEL])
    lo, hi = np.zeros(len(x0)), np.ones(len(x0))
    for _ in range(52):
        th = (0.5 * (lo + hi))[:, None]
        h01 = 3 * th ** 2 - 2 * th ** 3
        p = (1 - h01) * d0 + (th ** 3 - 2 * th ** 2 + th) * s0 + h01 * d1 + (th ** 3 - th ** 2) * s1
        inside = np.linalg.norm(p, axis=-1) <= radius
        hi, lo = np.where(inside, th[:, 0], hi), np.where(inside, lo, th[:, 0])
    return hi


def _step(loop: RigidLoop, x: NDArray, h: float | NDArray) -> NDArray:
    x = rk4_step(loop.derivative, x, h)
    with np.errstate(invalid="ignore", divide="ignore"):
        x[..., QUAT] /= np.linalg.norm(x[..., QUAT], axis=-1, keepdims=True)  # stays unit to rounding
    return x


def simulate_rigid(game: PursuitGame | ExactValue, xi_p0: ArrayLike, xi_e0: ArrayLike, *, dt: float, t_final: float,
                   capture_radius: float, K: ArrayLike = 5.0, v_p0: ArrayLike = 0.0, v_e0: ArrayLike = 0.0,
                   body: RigidBody | None = None, gains: AttitudeGains | None = None, chart: ThrustChart | None = None,
                   floor: ForceFloor | None = DEFAULT_FLOOR, evader_velocity: ArrayLike | None = None,
                   max_distance: float = 1e6, max_rate: float = 1e3, sample_every: int = 1) -> RigidResult:
    """Simulate ``G`` games of rigid-body players tracking their Nash velocities until capture or ``t_final``.

    Parameters
    ----------
    game : PursuitGame or ExactValue
        The game (3 axes); Theorem 2 must hold.
    xi_p0, xi_e0 : (G, 3) or (G, N_STATE) array_like
        Start positions [m] (then velocities ``v_p0``, ``v_e0`` and the aligned attitude and rates of
        :meth:`RigidLoop.aligned_start`), or full start states (quaternions are normalised).
    dt, t_final : float
        RK4 step and time limit [s]; the commands are re-evaluated at every RK4 stage.
    capture_radius : float
        ``r_p + r_e`` [m].
    K : float or (3,) array_like
        Backstepping gain (3.7), both players (seed: 5).
    body, gains, chart, floor, evader_velocity
        See :class:`RigidBody`, :class:`~uavgames.pursuit.attitude.AttitudeGains`,
        :class:`~uavgames.pursuit.attitude.ThrustChart`, :class:`~uavgames.pursuit.attitude.ForceFloor`
        (``None``: the seed's unshaped ``f_d``, exact tracking but unbounded rates where ``f_d`` nears 0),
        :class:`RigidLoop`.
    max_distance, max_rate : float
        ``|delta|`` [m] or ``|w|`` [rad/s] beyond which a game counts as diverged.
    sample_every : int
        Store every ``sample_every``-th step (and the last).

    Raises
    ------
    GameError
        A game starts inside the capture radius.
    SingularAttitudeError
        The desired attitude is undefined at the start.
    BudgetError
        The stored samples would exceed ``kinematic.MAX_STORED_BYTES``.
    """
    _check_numbers(dt=dt, t_final=t_final, capture_radius=capture_radius, max_distance=max_distance,
                   max_rate=max_rate, sample_every=sample_every)
    loop = RigidLoop.build(game, K=K, body=body, gains=gains, chart=chart, floor=floor, evader_velocity=evader_velocity)
    x = _start(loop, xi_p0, xi_e0, v_p0, v_e0)
    d0 = _distance(x)
    if np.any(d0 <= capture_radius):
        i = int(np.argmax(d0 <= capture_radius))
        raise GameError(f"game {i} starts captured: |delta0| = {d0[i]:.6g} m <= capture radius {capture_radius:.6g} m")
    n_steps = max(1, int(np.ceil(t_final / dt - 1e-9)))
    n_samples = n_steps // sample_every + 2
    need = n_samples * x.shape[0] * 2 * (N_STATE + 14) * 8
    if need > MAX_STORED_BYTES:
        raise BudgetError(f"{n_samples} samples x {x.shape[0]} games need {need / 2**30:.2f} GiB (budget "
                          f"{MAX_STORED_BYTES / 2**30:.0f} GiB); raise sample_every or dt, or split the batch")
    cmd = loop.commands(x)
    _require_defined(cmd, "t = 0")
    return _run(loop, x, cmd, float(dt), float(t_final), n_steps, float(capture_radius), float(max_distance),
                float(max_rate), int(sample_every))


_STORED = ("thrust", "torque", "v_desired", "f_desired", "q_desired")


class _Recorder:
    """Samples of the batch; each game's last commands are held after it ends."""

    def __init__(self, x: NDArray, cmd: RigidCommands) -> None:
        self.last = {name: getattr(cmd, name).copy() for name in _STORED}
        self.t, self.x, self.cmd = [0.0], [x.copy()], {name: [self.last[name].copy()] for name in _STORED}

    def hold(self, games: NDArray, cmd: RigidCommands, ok: NDArray) -> None:
        for name in _STORED:
            self.last[name][games[ok]] = getattr(cmd, name)[ok]

    def sample(self, t: float, x: NDArray) -> None:
        self.t.append(t)
        self.x.append(x.copy())
        for name in _STORED:
            self.cmd[name].append(self.last[name].copy())


def _run(loop, x, cmd, dt, t_final, n_steps, radius, max_distance, max_rate, sample_every) -> RigidResult:
    G = x.shape[0]
    active = np.ones(G, dtype=bool)
    exits, messages = [GameExit.TIME_LIMIT] * G, [""] * G
    t_end, t_cap, min_d = np.full(G, t_final), np.full(G, np.inf), _distance(x)
    rec = _Recorder(x, cmd)
    t = 0.0
    for k in range(1, n_steps + 1):
        h = min(dt, t_final - t)
        idx = np.flatnonzero(active)
        x0 = x[idx]
        x_new = _step(loop, x0, h)
        d_new = _distance(x_new)
        finite = np.all(np.isfinite(x_new), axis=(1, 2))
        rate = np.max(np.linalg.norm(np.where(finite[:, None, None], x_new, 0.0)[..., OMEGA], axis=-1), axis=-1)
        bad = ~finite | (np.where(finite, d_new, 0.0) > max_distance) | (rate > max_rate)
        hit = ~bad & (d_new <= radius)
        for i, fin, d, r in zip(idx[bad], finite[bad], d_new[bad], rate[bad]):
            exits[i], t_end[i] = GameExit.DIVERGED, t
            messages[i] = (f"diverged at t = {t:.6g} s: " + ("the desired attitude became undefined or the state "
                           "non-finite" if not fin else f"|delta| = {d:.3g} m, |w| = {r:.3g} rad/s beyond the bounds"))
        if np.any(hit):
            theta = _hermite_crossing(x0[hit], x_new[hit], h, radius)
            x_new[hit] = _step(loop, x0[hit], (theta * h)[:, None, None])
            d_new[hit] = _distance(x_new[hit])
            ev_cmd = loop._evaluate(x_new[hit])[0]
            rec.hold(idx[hit], ev_cmd, ev_cmd.defined)
            for i, th in zip(idx[hit], theta):
                exits[i], t_end[i], t_cap[i] = GameExit.CAPTURED, t + th * h, t + th * h
                messages[i] = f"captured at t = {t + th * h:.6g} s"
        keep = ~bad
        x[idx[keep]] = x_new[keep]
        min_d[idx[keep]] = np.minimum(min_d[idx[keep]], d_new[keep])
        active[idx[bad | hit]] = False
        t = t_final if k == n_steps else k * dt
        if k % sample_every == 0 or k == n_steps or not np.any(active):
            _sample_commands(loop, x, active, rec, exits, messages, t_end, t)
            rec.sample(t, x)
        if not np.any(active):
            break
    for i in np.flatnonzero(active):
        messages[i] = f"time limit {t_final:g} s, closest approach {min_d[i]:.4g} m"
    captured = np.array([e is GameExit.CAPTURED for e in exits])
    return RigidResult(
        t=readonly(rec.t), states=readonly(np.stack(rec.x)), **{n: readonly(np.stack(rec.cmd[n])) for n in _STORED},
        exit_reason=tuple(exits), messages=tuple(messages), captured=readonly(captured, bool),
        t_capture=readonly(t_cap), t_end=readonly(t_end), states_end=readonly(x), min_distance=readonly(min_d),
        capture_radius=radius, dt=dt)


def _sample_commands(loop, x, active, rec, exits, messages, t_end, t) -> None:
    """Commands of the active games at a sample; a game whose commands are undefined ends as diverged."""
    games = np.flatnonzero(active)
    if games.size == 0:
        return
    cmd = loop._evaluate(x[games])[0]
    rec.hold(games, cmd, cmd.defined)
    for i in games[~cmd.defined]:
        exits[i], t_end[i] = GameExit.DIVERGED, t
        messages[i] = f"diverged at t = {t:.6g} s: the desired attitude became undefined"
        active[i] = False
