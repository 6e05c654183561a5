"""Batched closed-loop simulation of quadrotors with the seed's cascade:
backstepping position loop (2.22) -> inverse kinematics (2.10)-(2.13) ->
attitude PID and mixing (2.14)-(2.18) -> rotor wrench (2.19)-(2.20) -> rigid
body (2.1)-(2.6).

Timing: the plant is integrated with a fixed step ``dt`` (RK4 by default); the
controller runs every ``control_dt`` (500 Hz, the seed's command rate, by
default) and its rotor commands are held constant in between.  ``control_dt``
must be a whole multiple of ``dt``; this is checked when the
:class:`SimConfig` is built.

:func:`simulate` advances all agents at once as ``(N, 12)`` arrays (no Python
loop over agents).  :func:`simulate_per_agent` is the plain reference: one
agent at a time with ``(12,)`` arrays, used by the tests to check the batched
path.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Protocol

import numpy as np

from uavgames.control.attitude import AttitudePID, AttitudeState, attitude_control
from uavgames.control.backstepping import BacksteppingGains, desired_force
from uavgames.control.inversion import desired_attitude, feasible_force
from uavgames.errors import RateError, ShapeError
from uavgames.models.layout import EULER, N_STATE, OMEGA, PHI, POS, THETA, VEL
from uavgames.models.quadrotor import QuadrotorParams, check_state, dynamics, rotor_wrench
from uavgames.sim.integrate import INTEGRATORS, whole_multiple
from uavgames.sim.result import ExitReason, SimResult

Progress = Callable[[float], None]


class Reference(Protocol):
    """Anything called as ``ref(t)`` returning ``(pos, vel, acc, yaw)`` with shapes
    (N, 3), (N, 3), (N, 3), (N,) for N agents (or (3,)... and () for one)."""

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]: ...


@dataclass(frozen=True)
class OffsetReference:
    """Every agent follows ``traj`` shifted by its own constant offset.

    Parameters
    ----------
    traj : trajectory from :mod:`uavgames.control.trajectory`
    offsets : (N, 3) array
        Per-agent offsets [m] (zeros for a single agent).
    """

    traj: object
    offsets: np.ndarray

    def __post_init__(self) -> None:
        off = np.atleast_2d(np.asarray(self.offsets, dtype=float))
        if off.ndim != 2 or off.shape[1] != 3:
            raise ShapeError(f"offsets must have shape (N, 3), got {np.shape(self.offsets)}")
        object.__setattr__(self, "offsets", off)

    @property
    def t_end(self) -> float:
        return float(getattr(self.traj, "t_end", 0.0))

    def __call__(self, t: float):
        p, v, a = self.traj(t)
        n = self.offsets.shape[0]
        yaw = np.full(n, float(getattr(self.traj, "yaw", 0.0)))
        return p + self.offsets, np.broadcast_to(v, (n, 3)).copy(), np.broadcast_to(a, (n, 3)).copy(), yaw

    def sample(self, times: np.ndarray):
        """Reference at all ``times`` (K,) at once: arrays (K, N, 3) x 3 and (K, N)."""
        p, v, a = self.traj(np.asarray(times, dtype=float))
        k, n = p.shape[0], self.offsets.shape[0]
        yaw = np.full((k, n), float(getattr(self.traj, "yaw", 0.0)))
        return (p[:, None, :] + self.offsets, np.repeat(v[:, None, :], n, axis=1),
                np.repeat(a[:, None, :], n, axis=1), yaw)

    def agent(self, i: int) -> "OffsetReference":
        """Reference of agent ``i`` alone (used by the per-agent path)."""
        return OffsetReference(self.traj, self.offsets[i : i + 1])


@dataclass(frozen=True)
class SimConfig:
    """Fixed-step simulation settings.

    Parameters
    ----------
    t_final : float
        Final time [s].
    dt : float
        Integration step [s].
    control_dt : float
        Control period [s]; must be a whole multiple of ``dt`` (checked).
    integrator : {"rk4", "euler"}
    inner_loop : {"pid", "ideal"}
        ``"pid"``: the seed's attitude PID and rotor model.  ``"ideal"``:
        Assumption 1 taken literally -- the attitude equals the commanded one
        and the thrust equals mu_d, so the applied force is exactly F_d.
    position_bound, velocity_bound, rate_bound : float
        A state beyond these (or non-finite) ends the run as ``diverged``.
    attitude_limit : float
        |roll| or |pitch| at or beyond this ends the run as ``singular-attitude``
        (the Euler kinematics (2.1) are singular at |theta| = pi/2).
    stop_on : {"any", "all"}
        ``"any"``: the agents are one system and the run stops when any agent
        fails (formations).  ``"all"``: agents are independent copies (Monte
        Carlo, sweeps): a failed agent is frozen at its last state with its
        last commands held, the others run on, and ``SimResult.agent_exit``
        tells each one's fate.
    """

    t_final: float = 40.0
    dt: float = 0.002
    control_dt: float = 0.002
    integrator: str = "rk4"
    inner_loop: str = "pid"
    position_bound: float = 1e4
    velocity_bound: float = 1e3
    rate_bound: float = 1e3
    attitude_limit: float = float(np.pi / 2 - 1e-3)
    stop_on: str = "any"

    def __post_init__(self) -> None:
        for name in ("t_final", "dt", "control_dt"):
            v = float(getattr(self, name))
            if not np.isfinite(v) or v <= 0:
                raise RateError(f"{name} must be a positive finite time in seconds, got {v!r}")
        whole_multiple(self.control_dt, self.dt, "control_dt", "dt")
        steps = self.t_final / self.control_dt
        if abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
            raise RateError(
                f"t_final = {self.t_final} s is not a whole number of control periods "
                f"({self.control_dt} s); use t_final = {round(steps) * self.control_dt:.6g}"
            )
        if self.integrator not in INTEGRATORS:
            raise ValueError(f"integrator must be one of {sorted(INTEGRATORS)}, got {self.integrator!r}")
        if self.stop_on not in ("any", "all"):
            raise ValueError(f"stop_on must be 'any' or 'all', got {self.stop_on!r}")
        if self.inner_loop not in ("pid", "ideal"):
            raise ValueError(f"inner_loop must be 'pid' or 'ideal', got {self.inner_loop!r}")

    @property
    def substeps(self) -> int:
        """Integration steps per control period."""
        return int(round(self.control_dt / self.dt))

    @property
    def n_control(self) -> int:
        """Number of control periods in the run."""
        return int(round(self.t_final / self.control_dt))


def _ideal_dynamics(x: np.ndarray, mu: np.ndarray, tau: np.ndarray, params: QuadrotorParams) -> np.ndarray:
    dx = dynamics(x, mu, tau, params)
    dx[..., EULER] = 0.0
    dx[..., OMEGA] = 0.0
    return dx


@dataclass
class _Buffers:
    t: np.ndarray
    states: np.ndarray
    pos_ref: np.ndarray
    vel_ref: np.ndarray
    force_des: np.ndarray
    euler_des: np.ndarray
    thrust: np.ndarray
    torque: np.ndarray
    rotor_speed: np.ndarray

    @classmethod
    def allocate(cls, k: int, batch: tuple[int, ...]) -> "_Buffers":
        def z(*tail):
            return np.full((k,) + batch + tail, np.nan)

        return cls(np.full(k, np.nan), z(N_STATE), z(3), z(3), z(3), z(3), z(), z(3), z(4))

    def truncate(self, k: int) -> "_Buffers":
        return _Buffers(*(getattr(self, f)[:k] for f in self.__dataclass_fields__))


def _state_bounds(cfg: SimConfig) -> np.ndarray:
    """Per-component bound on |x|: one vectorised comparison per step is the fast path."""
    b = np.full(N_STATE, np.inf)
    b[POS], b[VEL], b[OMEGA] = cfg.position_bound, cfg.velocity_bound, cfg.rate_bound
    b[PHI] = b[THETA] = cfg.attitude_limit
    return b


def _bad_state(x: np.ndarray, cfg: SimConfig) -> tuple[ExitReason | None, str]:
    """Exit reason if any agent left the valid region, with a message (slow path)."""
    finite = np.all(np.isfinite(x), axis=-1)
    big = (
        (np.max(np.abs(x[..., POS]), axis=-1) > cfg.position_bound)
        | (np.max(np.abs(x[..., VEL]), axis=-1) > cfg.velocity_bound)
        | (np.max(np.abs(x[..., OMEGA]), axis=-1) > cfg.rate_bound)
    )
    diverged = ~finite | big
    if np.any(diverged):
        agents = np.flatnonzero(np.atleast_1d(diverged)).tolist()
        return ExitReason.DIVERGED, f"state of agent(s) {agents} left the bounded region"
    tilt = np.maximum(np.abs(x[..., PHI]), np.abs(x[..., THETA]))
    singular = tilt >= cfg.attitude_limit
    if np.any(singular):
        agents = np.flatnonzero(np.atleast_1d(singular)).tolist()
        return ExitReason.SINGULAR_ATTITUDE, f"|roll| or |pitch| of agent(s) {agents} reached pi/2"
    return None, ""


class ForceLaw(Protocol):
    """Outer loop of the cascade: called once per control step, in time order,
    with the plant states ``x`` (batch + (12,)); returns the desired force F_d
    (batch + (3,)), the position and velocity each agent is meant to have
    (for logging and metrics) and the commanded yaw (batch).  A law may keep
    memory between calls (communication buffers); ``start`` is called first."""

    def start(self, times: np.ndarray, batch: tuple[int, ...]) -> None: ...

    def __call__(self, k: int, t: float, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]: ...


@dataclass
class TrackingLaw:
    """Backstepping (2.22) of every agent on its own reference."""

    reference: Reference
    gains: BacksteppingGains
    params: QuadrotorParams

    def start(self, times: np.ndarray, batch: tuple[int, ...]) -> None:
        self._batch = batch
        self._sampled = self.reference.sample(times) if hasattr(self.reference, "sample") else None

    def __call__(self, k: int, t: float, x: np.ndarray):
        batch = self._batch
        if self._sampled is not None:  # whole reference at once: one vectorised call
            pos_d, vel_d, acc_d, yaw_d = (a[k] for a in self._sampled)
        else:
            pos_d, vel_d, acc_d, yaw_d = self.reference(t)
        pos_d, vel_d, acc_d = (np.reshape(a, batch + (3,)) for a in (pos_d, vel_d, acc_d))
        f_d = desired_force(pos_d - x[..., POS], vel_d - x[..., VEL], acc_d, self.gains, self.params)  # (2.22)
        return f_d, pos_d, vel_d, np.reshape(yaw_d, batch)


def _run(
    params: QuadrotorParams,
    pid: AttitudePID,
    law: ForceLaw,
    x0: np.ndarray,
    cfg: SimConfig,
    progress: Progress | None,
) -> SimResult:
    x = np.array(x0, dtype=float, copy=True)
    batch = x.shape[:-1]
    step = INTEGRATORS[cfg.integrator]
    plant = _ideal_dynamics if cfg.inner_loop == "ideal" else dynamics
    n = cfg.n_control
    buf = _Buffers.allocate(n + 1, batch)
    att = AttitudeState.zeros(batch)
    Tc, dt, ns = cfg.control_dt, cfg.dt, cfg.substeps
    independent = cfg.stop_on == "all"
    alive = np.ones(batch, dtype=bool)
    agent_exit = np.full(batch, ExitReason.FINISHED.value, dtype=object)
    agent_t_end = np.full(batch, float(n * Tc))
    exit_reason, message = ExitReason.FINISHED, f"reached t_final = {cfg.t_final} s"
    first_failure: tuple[ExitReason, str] | None = None
    report_every = max(1, n // 100)
    k_last = n
    bounds = _state_bounds(cfg)
    hover_force = np.array([0.0, 0.0, params.weight])
    times = np.arange(n + 1) * Tc
    law.start(times, batch)

    def retire(mask, reason: ExitReason, why: str, t_end: float) -> None:
        nonlocal first_failure
        agent_exit[mask] = reason.value
        agent_t_end[mask] = t_end
        alive[mask] = False
        if first_failure is None:
            first_failure = (reason, why)

    for k in range(n + 1):
        t = times[k]
        f_d, pos_d, vel_d, yaw_d = law(k, t, x)
        buf.t[k] = t
        buf.states[k] = x
        buf.pos_ref[k], buf.vel_ref[k], buf.force_des[k] = pos_d, vel_d, f_d
        infeasible = alive & ~feasible_force(f_d, params)
        if np.any(infeasible):
            if k == 0:
                desired_attitude(f_d, yaw_d, params)  # raises SingularAttitudeError with details
            agents = np.flatnonzero(np.atleast_1d(infeasible)).tolist()
            why = (f"desired force of agent(s) {agents} has f_zd <= 0 at t = {t:.4g} s "
                   "(no attitude realises it, seed 2.10-2.12)")
            if not independent:
                exit_reason, message = ExitReason.SINGULAR_ATTITUDE, why + "; the run stops at the last feasible sample"
                agent_exit[infeasible] = ExitReason.SINGULAR_ATTITUDE.value
                k_last = k - 1
                break
            retire(infeasible, ExitReason.SINGULAR_ATTITUDE, why, float(times[k - 1]))
        if not np.all(alive):  # retired agents: a harmless stand-in command, discarded below
            f_d = np.where(alive[..., None], f_d, hover_force)
        eta_d, mu_d, wdot_d = desired_attitude(f_d, yaw_d, params)  # (2.10)-(2.13)
        if cfg.inner_loop == "ideal":
            x_cmd = x.copy()
            x_cmd[..., EULER] = eta_d
            x_cmd[..., OMEGA] = 0.0
            x = np.where(alive[..., None], x_cmd, x)
            buf.states[k] = x
            mu, tau = mu_d, np.zeros(batch + (3,))
            # rotor speeds that give mu_d with zero torque (2.19)-(2.20)
            rotor = np.repeat(np.sqrt(mu_d / (4.0 * params.k_thrust))[..., None], 4, axis=-1)
        else:
            rotor, att, _ = attitude_control(
                att, x[..., EULER], x[..., OMEGA], eta_d, wdot_d, params, pid, Tc
            )  # (2.14)-(2.18)
            mu, tau = rotor_wrench(params, rotor)  # (2.19)-(2.20)
        buf.euler_des[k] = eta_d
        buf.thrust[k], buf.torque[k], buf.rotor_speed[k] = mu, tau, rotor
        if not np.all(alive):
            if k == 0 or not np.any(alive):
                k_last = k if np.any(alive) else max(k - 1, 0)
                break
            for name in ("force_des", "euler_des", "thrust", "torque", "rotor_speed"):
                arr = getattr(buf, name)
                dead = ~alive if arr.ndim == 1 + len(batch) else (~alive)[..., None]
                arr[k] = np.where(dead, arr[k - 1], arr[k])  # retired agents: last commands held
        if k == n:
            break

        def f(xx, mu=mu, tau=tau):
            return plant(xx, mu, tau, params)

        x_prev = x
        for _ in range(ns):
            x = step(f, x, dt)
        if not np.all(alive):
            x = np.where(alive[..., None], x, x_prev)  # retired agents stay frozen
        out_of_bounds = alive & ~np.all(np.abs(x) <= bounds, axis=-1)  # also True for NaN
        if np.any(out_of_bounds):
            t_next = (k + 1) * Tc
            # an agent whose step produced NaN/inf keeps its last finite state: no NaN is stored
            x = np.where(np.all(np.isfinite(x), axis=-1, keepdims=True), x, x_prev)
            if not independent:
                reason, why = _bad_state(x, cfg)
                exit_reason, message = reason, f"{why} at t = {t_next:.4g} s"
                # keep the offending state as the last sample so the user sees it
                buf.t[k + 1] = t_next
                buf.states[k + 1] = x
                for name in ("pos_ref", "vel_ref", "force_des", "euler_des", "thrust", "torque", "rotor_speed"):
                    getattr(buf, name)[k + 1] = getattr(buf, name)[k]  # commands held (ZOH)
                agent_exit[out_of_bounds] = reason.value
                agent_t_end[out_of_bounds] = t_next
                k_last = k + 1
                break
            for i in np.flatnonzero(np.atleast_1d(out_of_bounds)):
                idx = (i,) if batch else ()
                reason, why = _bad_state(x[idx], cfg)
                mask = np.zeros(batch, dtype=bool)
                mask[idx] = True
                retire(mask, reason, f"agent {i}: {why} at t = {t_next:.4g} s", t_next)
        if progress is not None and k % report_every == 0:
            progress(k / n)
    if progress is not None:
        progress(1.0)
    if not independent and exit_reason is not ExitReason.FINISHED:
        t_stop = float(times[max(k_last, 0)])
        stopped = (agent_exit == ExitReason.FINISHED.value)
        agent_exit[stopped] = ExitReason.STOPPED.value
        agent_t_end[...] = np.minimum(agent_t_end, t_stop)
    if independent and first_failure is not None:
        n_failed = int(np.sum(agent_exit != ExitReason.FINISHED.value))
        exit_reason = first_failure[0]
        message = (f"{n_failed} of {max(1, int(np.size(alive)))} agent(s) ended early; first: {first_failure[1]}; "
                   "the others ran on (stop_on='all')")
    out = buf.truncate(k_last + 1)
    return SimResult(
        **vars(out),  # the time series, one buffer per SimResult array field
        exit_reason=exit_reason, message=message, dt=cfg.dt, control_dt=cfg.control_dt,
        agent_exit=np.atleast_1d(agent_exit).astype(str), agent_t_end=np.atleast_1d(agent_t_end),
    )


def _initial_states(x0) -> np.ndarray:
    x0 = check_state(np.atleast_2d(np.asarray(x0, dtype=float)), "x0")
    if x0.ndim != 2:
        raise ShapeError(f"x0 must have shape (N, {N_STATE}); got {x0.shape}")
    return x0


def simulate(
    params: QuadrotorParams,
    gains: BacksteppingGains,
    pid: AttitudePID,
    reference: Reference,
    x0: np.ndarray,
    config: SimConfig | None = None,
    progress: Progress | None = None,
) -> SimResult:
    """Simulate N quadrotors at once (batched path).

    Parameters
    ----------
    params : QuadrotorParams
    gains : BacksteppingGains
        K1, K2 of (2.22).
    pid : AttitudePID
        Table 1 gains of (2.15).
    reference : Reference
        E.g. :class:`OffsetReference`; returns (N, 3) pos/vel/acc and (N,) yaw.
    x0 : (N, 12) array
        Initial states (layout :mod:`uavgames.models.layout`).
    config : SimConfig, optional
    progress : callable, optional
        Called with the completed fraction in [0, 1].

    Returns
    -------
    SimResult
        Arrays of shape (K, N, ...); ``exit_reason`` tells why it ended.  Metrics
        are computed from it by :func:`uavgames.sim.metrics.tracking_metrics`.

    Notes
    -----
    A run whose states diverge stops at the control step where that is seen,
    with ``exit_reason = diverged``; no overflow warning is raised.  All agents
    stop together: they are one simulated system.
    """
    cfg = config or SimConfig()
    x0 = _initial_states(x0)
    with np.errstate(over="ignore", invalid="ignore"):
        return _run(params, pid, TrackingLaw(reference, gains, params), x0, cfg, progress)


def simulate_law(
    params: QuadrotorParams,
    pid: AttitudePID,
    law: ForceLaw,
    x0: np.ndarray,
    config: SimConfig | None = None,
    progress: Progress | None = None,
) -> SimResult:
    """Simulate N quadrotors whose outer loop is any :class:`ForceLaw` (e.g. the
    distributed formation law of :mod:`uavgames.formation`); same cascade,
    timing and exit handling as :func:`simulate`."""
    cfg = config or SimConfig()
    x0 = _initial_states(x0)
    with np.errstate(over="ignore", invalid="ignore"):
        return _run(params, pid, law, x0, cfg, progress)


def simulate_per_agent(
    params: QuadrotorParams,
    gains: BacksteppingGains,
    pid: AttitudePID,
    reference: OffsetReference,
    x0: np.ndarray,
    config: SimConfig | None = None,
) -> SimResult:
    """Reference implementation: a plain loop over agents, each simulated alone
    with ``(12,)`` state arrays.  Same inputs and outputs as :func:`simulate`;
    slower, and kept to check the batched path."""
    cfg = config or SimConfig()
    x0 = _initial_states(x0)
    runs = []
    with np.errstate(over="ignore", invalid="ignore"):
        for i in range(x0.shape[0]):
            ref_i = reference.agent(i)

            def single(t, ref_i=ref_i):
                p, v, a, yaw = ref_i(t)
                return p[0], v[0], a[0], yaw[0]

            runs.append(_run(params, pid, TrackingLaw(single, gains, params), x0[i], cfg, None))
    k = min(r.t.shape[0] for r in runs)
    worst = next((r for r in runs if r.exit_reason is not ExitReason.FINISHED), runs[0])

    def stack(name):
        return np.stack([getattr(r, name)[:k] for r in runs], axis=1)

    return SimResult(
        t=runs[0].t[:k], states=stack("states"), pos_ref=stack("pos_ref"), vel_ref=stack("vel_ref"),
        force_des=stack("force_des"), euler_des=stack("euler_des"), thrust=stack("thrust"),
        torque=stack("torque"), rotor_speed=stack("rotor_speed"), exit_reason=worst.exit_reason,
        message=worst.message, dt=cfg.dt, control_dt=cfg.control_dt,
        agent_exit=np.concatenate([r.agent_exit for r in runs]),
        agent_t_end=np.concatenate([r.agent_t_end for r in runs]),
    )
