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

import math
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from uavgames.control.attitude import AttitudePID, AttitudeState, attitude_control
from uavgames.control.backstepping import BacksteppingGains
from uavgames.control.inversion import desired_attitude, feasible_force
from uavgames.errors import NotFiniteError, RateError, ShapeError
from uavgames.models.layout import EULER, N_STATE, OMEGA, PHI, POS, THETA, VEL
from uavgames.models.quadrotor import QuadrotorParams, check_state, dynamics, rotor_wrench
from uavgames.sim.guard import FLUSH_SAMPLES, FLUSH_SECONDS, SampleSink, StopSignal, check_budget
from uavgames.sim.integrate import INTEGRATORS, whole_multiple
from uavgames.sim.laws import ForceLaw, OffsetReference, Reference, TrackingLaw, check_law_output
from uavgames.sim.result import ExitReason, SimResult
from uavgames.sim.sampling import Decimated, decimate

__all__ = ["SimConfig", "simulate", "simulate_law", "simulate_per_agent", "Reference", "OffsetReference",
           "ForceLaw", "TrackingLaw", "Progress"]

Progress = Callable[[float], None]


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
    sample_dt : float, "none" or None
        Store a sample every ``sample_dt`` seconds (a whole multiple of ``control_dt`` that divides
        ``t_final``; checked); None: every control period; ``"none"``: no time series, metrics only.
        The controller and integrator run at their own rates whatever it is, and the metrics
        (:attr:`SimResult.running`) cover every control period.
    keep_samples : bool
        False: the samples only stream into the run's sink (the MCAP log) and are not kept, so memory does not
        grow with the run's length (compiled fast path; the numpy reference keeps its arrays until the end);
        the result then has no time series, only the running metrics.
    hover_window : float
        The running metrics' thrust average covers the last ``hover_window`` seconds of the run.
    t_mark : float or None
        The running metrics record the position error at the first control period at or after it (the
        trajectory's end, for ``position_error_at_trajectory_end_m``).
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
    sample_dt: float | str | None = None
    keep_samples: bool = True
    hover_window: float = 2.0
    t_mark: float | None = None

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
        if isinstance(self.sample_dt, str) and self.sample_dt != "none":
            raise RateError(f"sample_dt must be a time in seconds, 'none' or None; got {self.sample_dt!r}")
        if not isinstance(self.keep_samples, bool):
            raise ValueError(f"keep_samples must be True or False, got {self.keep_samples!r}")
        if self.sample_dt is not None and self.sample_dt != "none":
            if not (np.isfinite(self.sample_dt) and self.sample_dt > 0):
                raise RateError(f"sample_dt must be a positive finite time in seconds, got {self.sample_dt!r}")
            every = whole_multiple(self.sample_dt, self.control_dt, "sample_dt", "control_dt")
            if self.n_control % every:
                raise RateError(f"t_final = {self.t_final} s is not a whole number of sample periods "
                                f"({self.sample_dt} s): the last sample must be the run's end; use a sample_dt "
                                f"that divides t_final")

    @property
    def substeps(self) -> int:
        """Integration steps per control period."""
        return int(round(self.control_dt / self.dt))

    @property
    def sample_every(self) -> int:
        """Control periods per stored sample (0: none stored)."""
        if self.sample_dt is None:
            return 1
        if self.sample_dt == "none":
            return 0
        return int(round(float(self.sample_dt) / self.control_dt))

    @property
    def n_samples(self) -> int:
        """Stored samples of a run that reaches t_final."""
        every = self.sample_every
        return self.n_control // every + 1 if every else 0

    @property
    def n_control(self) -> int:
        """Number of control periods in the run."""
        return int(round(self.t_final / self.control_dt))


def _ideal_dynamics(x: np.ndarray, mu: np.ndarray, tau: np.ndarray, params: QuadrotorParams) -> np.ndarray:
    dx = dynamics(x, mu, tau, params)
    dx[..., EULER] = 0.0
    dx[..., OMEGA] = 0.0
    return dx


#: SimResult arrays that hold the commands of a sample (held for retired agents, ZOH after a divergence)
_COMMANDS = ("force_des", "euler_des", "thrust", "torque", "rotor_speed")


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

    def rows(self, k0: int, k1: int) -> "_Buffers":
        """Samples ``k0 <= k < k1`` (views)."""
        return _Buffers(*(getattr(self, f)[k0:k1] for f in self.__dataclass_fields__))

    def truncate(self, k: int) -> "_Buffers":
        return self.rows(0, k)


class _Streamer:
    """Hands the completed samples to a sink: at least every FLUSH_SECONDS of wall time, at most
    FLUSH_SAMPLES at a time (no-op without a sink)."""

    def __init__(self, sink: SampleSink | None, buf: _Buffers) -> None:
        self.sink, self.buf, self.sent, self.last = sink, buf, 0, time.monotonic()

    def due(self, k: int) -> None:
        """Samples before ``k`` are complete; send them if it is time."""
        if self.sink is not None and (k - self.sent >= FLUSH_SAMPLES or time.monotonic() - self.last >= FLUSH_SECONDS):
            self.flush(k)

    def flush(self, k: int) -> None:
        self.last = time.monotonic()  # counted from the start of a flush: one begins every FLUSH_SECONDS
        if self.sink is not None and k > self.sent:
            self.sink.add(self.buf.rows(self.sent, k))
            self.sent = k


def _state_bounds(cfg: SimConfig) -> np.ndarray:
    """Per-component bound on |x|: one vectorised comparison per step is the fast path."""
    b = np.full(N_STATE, np.inf)
    b[POS], b[VEL], b[OMEGA] = cfg.position_bound, cfg.velocity_bound, cfg.rate_bound
    b[PHI] = b[THETA] = cfg.attitude_limit
    return b


def _finite(a: np.ndarray) -> np.ndarray:
    """Per agent: all entries of the last axis finite."""
    return np.all(np.isfinite(a), axis=-1)


def _agents(mask: np.ndarray) -> list[int]:
    return np.flatnonzero(np.atleast_1d(mask)).tolist()


def _bad_state(x: np.ndarray, cfg: SimConfig) -> tuple[ExitReason, str]:
    """Exit reason of a state outside the valid region (the step's raw result, NaN included), with a
    message (slow path; only called once the fast bound check failed)."""
    nonfinite = ~np.all(np.isfinite(x), axis=-1)
    with np.errstate(invalid="ignore"):
        big = ~nonfinite & (
            (np.max(np.abs(x[..., POS]), axis=-1) > cfg.position_bound)
            | (np.max(np.abs(x[..., VEL]), axis=-1) > cfg.velocity_bound)
            | (np.max(np.abs(x[..., OMEGA]), axis=-1) > cfg.rate_bound)
        )
    parts = []
    if np.any(nonfinite):
        parts.append(f"state of agent(s) {_agents(nonfinite)} became non-finite (the integration step overflowed)")
    if np.any(big):
        parts.append(f"state of agent(s) {_agents(big)} left the bounded region")
    if parts:
        return ExitReason.DIVERGED, "; ".join(parts)
    tilt = np.maximum(np.abs(x[..., PHI]), np.abs(x[..., THETA]))
    singular = tilt >= cfg.attitude_limit
    if np.any(singular):
        return ExitReason.SINGULAR_ATTITUDE, f"|roll| or |pitch| of agent(s) {_agents(singular)} reached pi/2"
    return ExitReason.DIVERGED, "state left the valid region"  # not reached: the fast check failed for a reason


def _run(
    params: QuadrotorParams,
    pid: AttitudePID,
    law: ForceLaw,
    x0: np.ndarray,
    cfg: SimConfig,
    progress: Progress | None,
    sink: SampleSink | None = None,
    stop: StopSignal | None = None,
) -> SimResult:
    x = np.array(x0, dtype=float, copy=True)
    batch = x.shape[:-1]
    step = INTEGRATORS[cfg.integrator]
    plant = _ideal_dynamics if cfg.inner_loop == "ideal" else dynamics
    n = cfg.n_control
    check_budget(n + 1, batch, n * cfg.substeps, cfg.control_dt, cfg.dt)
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
    if sink is not None and cfg.sample_every != 1:
        sink = Decimated(sink, cfg.sample_every)
    if sink is not None:
        sink.start(math.prod(batch), cfg.dt, cfg.control_dt)
    stream = _Streamer(sink, buf)

    def retire(mask, reason: ExitReason, why: str, t_end: float) -> None:
        nonlocal first_failure
        agent_exit[mask] = reason.value
        agent_t_end[mask] = t_end
        alive[mask] = False
        if first_failure is None:
            first_failure = (reason, why)

    def overflowed(bad, why: str) -> bool:
        """Agents whose control loop overflowed at step k: True when the whole run must stop there."""
        nonlocal exit_reason, message, k_last
        if k == 0:
            raise NotFiniteError(why + ": gains, graph weights or errors too large; nothing was simulated")
        if not independent:
            exit_reason, message = ExitReason.DIVERGED, why + "; the run stops at the last finite sample"
            agent_exit[bad] = ExitReason.DIVERGED.value
            k_last = k - 1
            return True
        retire(bad, ExitReason.DIVERGED, why, float(times[k - 1]))
        return False

    for k in range(n + 1):
        t = times[k]
        if k > 0:
            if stop is not None and stop.is_set():
                exit_reason, k_last = ExitReason.INTERRUPTED, k - 1
                message = f"interrupted by {stop.reason or 'a stop request'} at t = {times[k - 1]:.4g} s"
                break
            stream.due(k)
        out = law(k, t, x)
        if k == 0:
            check_law_output(out, batch)
        f_d, pos_d, vel_d, yaw_d = out
        buf.t[k] = t
        buf.states[k] = x
        buf.pos_ref[k], buf.vel_ref[k], buf.force_des[k] = pos_d, vel_d, f_d
        overflow = alive & ~_finite(f_d)
        if np.any(overflow) and overflowed(overflow, f"desired force of agent(s) {_agents(overflow)} is not finite "
                                           f"at t = {t:.4g} s (the outer loop overflowed)"):
            break
        infeasible = alive & ~feasible_force(f_d, params)
        if np.any(infeasible):
            if k == 0:
                desired_attitude(f_d, yaw_d, params)  # raises SingularAttitudeError with details
            why = (f"desired force of agent(s) {_agents(infeasible)} has f_zd <= 0 at t = {t:.4g} s "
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
        overflow = alive & ~(_finite(eta_d) & _finite(mu[..., None]) & _finite(tau) & _finite(rotor))
        if np.any(overflow) and overflowed(overflow, f"commands of agent(s) {_agents(overflow)} are not finite at "
                                           f"t = {t:.4g} s (the inversion or inner loop overflowed)"):
            break
        buf.euler_des[k] = eta_d
        buf.thrust[k], buf.torque[k], buf.rotor_speed[k] = mu, tau, rotor
        if not np.all(alive):
            if k == 0 or not np.any(alive):
                k_last = k if np.any(alive) else max(k - 1, 0)
                break
            for name in _COMMANDS:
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
            x_raw = x
            # an agent whose step produced NaN/inf keeps its last finite state: no NaN is stored
            x = np.where(np.all(np.isfinite(x), axis=-1, keepdims=True), x, x_prev)
            if not independent:
                reason, why = _bad_state(x_raw, cfg)
                exit_reason, message = reason, f"{why} at t = {t_next:.4g} s"
                # keep the offending state as the last sample so the user sees it
                buf.t[k + 1] = t_next
                buf.states[k + 1] = x
                for name in ("pos_ref", "vel_ref") + _COMMANDS:
                    getattr(buf, name)[k + 1] = getattr(buf, name)[k]  # commands held (ZOH)
                agent_exit[out_of_bounds] = reason.value
                agent_t_end[out_of_bounds] = t_next
                k_last = k + 1
                break
            for i in _agents(out_of_bounds):
                idx = (i,) if batch else ()
                reason, why = _bad_state(x_raw[idx], cfg)
                mask = np.zeros(batch, dtype=bool)
                mask[idx] = True
                retire(mask, reason, f"agent {i}: {why} at t = {t_next:.4g} s", t_next)
        if progress is not None and k % report_every == 0:
            progress(k / n)
    stream.flush(k_last + 1)
    if progress is not None and exit_reason is not ExitReason.INTERRUPTED:
        progress(1.0)
    exit_reason, message = _final_exit(exit_reason, message, first_failure, independent, agent_exit, agent_t_end,
                                       float(times[max(k_last, 0)]), alive)
    out = buf.truncate(k_last + 1)
    return decimate(SimResult(
        **vars(out),  # the time series, one buffer per SimResult array field
        exit_reason=exit_reason, message=message, dt=cfg.dt, control_dt=cfg.control_dt,
        agent_exit=np.atleast_1d(agent_exit).astype(str), agent_t_end=np.atleast_1d(agent_t_end),
    ), cfg)


def _final_exit(exit_reason: ExitReason, message: str, first_failure, independent: bool, agent_exit: np.ndarray,
                agent_t_end: np.ndarray, t_stop: float, alive: np.ndarray) -> tuple[ExitReason, str]:
    """The run's exit reason and message, and each agent's fate (``agent_exit``, ``agent_t_end``, in place)."""
    running = agent_exit == ExitReason.FINISHED.value
    if exit_reason is ExitReason.INTERRUPTED:
        agent_exit[running] = ExitReason.INTERRUPTED.value
        agent_t_end[...] = np.minimum(agent_t_end, t_stop)
        if independent and first_failure is not None:
            n_failed = int(np.sum(~running))
            message += f"; {n_failed} agent(s) had ended early; first: {first_failure[1]}"
        return exit_reason, message
    if not independent and exit_reason is not ExitReason.FINISHED:
        agent_exit[running] = ExitReason.STOPPED.value
        agent_t_end[...] = np.minimum(agent_t_end, t_stop)
    if independent and first_failure is not None:
        n_failed = int(np.sum(~running))
        exit_reason = first_failure[0]
        message = (f"{n_failed} of {max(1, int(np.size(alive)))} agent(s) ended early; first: {first_failure[1]}; "
                   "the others ran on (stop_on='all')")
    return exit_reason, message


def _initial_states(x0) -> np.ndarray:
    x0 = check_state(np.atleast_2d(np.asarray(x0, dtype=float)), "x0")
    if x0.ndim != 2 or x0.shape[0] == 0:
        raise ShapeError(f"x0 must have shape (N, {N_STATE}) with N >= 1 agents; got {x0.shape}")
    return x0


def _check_offsets(reference, x0: np.ndarray, what: str) -> None:
    offsets = getattr(reference, "offsets", None)
    if offsets is not None and np.shape(offsets)[0] != x0.shape[0]:
        raise ShapeError(f"{what} has {np.shape(offsets)[0]} agent offsets (shape {np.shape(offsets)}) but x0 has "
                         f"{x0.shape[0]} agents (shape {x0.shape}); give one offset row per agent")


def simulate(
    params: QuadrotorParams,
    gains: BacksteppingGains,
    pid: AttitudePID,
    reference: Reference,
    x0: np.ndarray,
    config: SimConfig | None = None,
    progress: Progress | None = None,
    *,
    sink: SampleSink | None = None,
    stop: StopSignal | None = None,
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
    sink : SampleSink, optional
        Receives the stored samples while the run proceeds (at least once per second of
        wall time; :mod:`uavgames.sim.guard`), e.g. a streaming MCAP log.
    stop : StopFlag, optional
        Checked once per control period; when set, the run ends as ``interrupted``.

    Returns
    -------
    SimResult
        Arrays of shape (K, N, ...); ``exit_reason`` tells why it ended.  Metrics
        are computed from it by :func:`uavgames.sim.metrics.tracking_metrics`.

    Raises
    ------
    ShapeError
        If x0 is not (N, 12) or the reference does not give one row per agent.
    BudgetError
        If the run is larger than the budgets of :mod:`uavgames.sim.guard` (checked
        before anything is allocated).

    Notes
    -----
    A run whose states diverge stops at the control step where that is seen,
    with ``exit_reason = diverged``; no overflow warning is raised.  All agents
    stop together: they are one simulated system.
    """
    cfg = config or SimConfig()
    x0 = _initial_states(x0)
    _check_offsets(reference, x0, "the reference")
    with np.errstate(over="ignore", invalid="ignore"):
        return _run(params, pid, TrackingLaw(reference, gains, params), x0, cfg, progress, sink, stop)


def simulate_law(
    params: QuadrotorParams,
    pid: AttitudePID,
    law: ForceLaw,
    x0: np.ndarray,
    config: SimConfig | None = None,
    progress: Progress | None = None,
    *,
    sink: SampleSink | None = None,
    stop: StopSignal | None = None,
) -> SimResult:
    """Simulate N quadrotors whose outer loop is any :class:`ForceLaw` (e.g. the
    distributed formation law of :mod:`uavgames.formation`); same cascade,
    timing, checks, streaming, stop flag and exit handling as :func:`simulate`."""
    cfg = config or SimConfig()
    x0 = _initial_states(x0)
    with np.errstate(over="ignore", invalid="ignore"):
        return _run(params, pid, law, x0, cfg, progress, sink, stop)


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
    _check_offsets(reference, x0, "the reference")
    check_budget(cfg.n_control + 1, x0.shape[:1], cfg.n_control * cfg.substeps, cfg.control_dt, cfg.dt)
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
