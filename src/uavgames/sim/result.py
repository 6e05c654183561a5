"""Result objects returned by the simulator (data only; plotting reads them)."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np

from uavgames.models.layout import EULER, POS


class ExitReason(str, Enum):
    """Why a simulation ended."""

    FINISHED = "finished"  #: reached the requested final time
    DIVERGED = "diverged"  #: a state left the finite/bounded region
    SINGULAR_ATTITUDE = "singular-attitude"  #: |roll| or |pitch| reached pi/2, or f_zd <= 0
    STOPPED = "stopped"  #: (per agent) halted because another agent of the same system failed
    INTERRUPTED = "interrupted"  #: stopped on request (SIGINT / SIGTERM) at the last completed sample


@dataclass(frozen=True, eq=False)
class RunningMetrics:
    """Per-agent sums over *every* control period of a run, kept while it proceeds, so that its metrics do
    not depend on how many samples were stored (``SimConfig.sample_dt``).  All (N,) arrays.

    ``sum_sq_err``, ``max_err``, ``last_err``: of the position error ``|pos_ref - pos|`` (sum of squares, max,
    the last step's); ``max_tilt``: max of ``max(|phi|, |theta|)`` [rad]; ``window_thrust``, ``window_count``:
    sum and number of the applied thrusts in the last ``hover_window`` seconds of the planned run (zero for a
    run that ended early: its ``hover_thrust_N`` is then omitted);
    ``err_at_mark``: the error at the first step at or after ``t_mark`` (NaN if none); ``count``: steps.
    """

    sum_sq_err: np.ndarray
    max_err: np.ndarray
    last_err: np.ndarray
    max_tilt: np.ndarray
    window_thrust: np.ndarray
    window_count: np.ndarray
    err_at_mark: np.ndarray
    count: np.ndarray
    hover_window: float
    t_mark: float | None


@dataclass(frozen=True, eq=False)
class SimResult:
    """Trajectory of a (batched) quadrotor simulation.

    Samples are stored once per control period, at the instant the control
    is computed (zero-order hold over the period that follows).

    Attributes
    ----------
    t : (K,) array
        Sample times [s].
    states : (K, N, 12) array
        Plant states, layout :data:`uavgames.models.quadrotor.STATE`
        (position, velocity in the Earth frame, Euler angles phi/theta/psi,
        body rates p/q/r).
    pos_ref, vel_ref : (K, N, 3) arrays
        Desired position and velocity of each agent.
    force_des : (K, N, 3) array
        Desired force F_d (2.22), Earth frame [N].
    euler_des : (K, N, 3) array
        Desired Euler angles (2.10)-(2.11) with the commanded yaw.
    thrust : (K, N) array
        Total thrust mu = k * sum(Omega_i^2) actually applied [N] (2.20).
    torque : (K, N, 3) array
        Body torques (2.19) actually applied [N m].
    rotor_speed : (K, N, 4) array
        Rotor speeds applied [rad/s] (after saturation).
    exit_reason : ExitReason
    message : str
        Human-readable detail of the exit reason (which agent, which time).
    agent_exit : (N,) array of str
        Each agent's :class:`ExitReason` value.
    agent_t_end : (N,) array
        Time of each agent's last valid sample [s]; samples after it (a frozen
        agent under ``stop_on='all'``) are not part of its trajectory.
    dt, control_dt : float
        Integration step and control period [s].
    """

    t: np.ndarray
    states: np.ndarray
    pos_ref: np.ndarray
    vel_ref: np.ndarray
    force_des: np.ndarray
    euler_des: np.ndarray
    thrust: np.ndarray
    torque: np.ndarray
    rotor_speed: np.ndarray
    exit_reason: ExitReason
    message: str
    dt: float
    control_dt: float
    agent_exit: np.ndarray | None = None
    agent_t_end: np.ndarray | None = None
    #: the stored samples are every ``sample_every``-th control period (1: all; 0: none, metrics only)
    sample_every: int = 1
    #: metrics over every control period (see :class:`RunningMetrics`); None when all samples are stored
    running: RunningMetrics | None = None
    #: time of the run's last control period [s] (``t[-1]`` when all samples are stored)
    t_last: float | None = None

    def __post_init__(self) -> None:
        n = self.states.shape[1]
        if self.agent_exit is None:
            object.__setattr__(self, "agent_exit", np.full(n, self.exit_reason.value))
        if self.agent_t_end is None:
            object.__setattr__(self, "agent_t_end", np.full(n, float(self.t[-1])))
        if self.t_last is None:
            object.__setattr__(self, "t_last", float(self.t[-1]) if self.t.size else 0.0)
        if self.sample_every != 1 and self.running is None:
            raise ValueError("a SimResult with decimated samples (sample_every != 1) needs its running metrics")

    @property
    def valid(self) -> np.ndarray:
        """(K, N) mask of samples that belong to each agent's own run."""
        return self.t[:, None] <= self.agent_t_end[None, :] + 1e-12

    @property
    def n_agents(self) -> int:
        return int(self.states.shape[1])

    @property
    def position(self) -> np.ndarray:
        """(K, N, 3) positions."""
        return self.states[:, :, POS]

    @property
    def euler(self) -> np.ndarray:
        """(K, N, 3) Euler angles (phi, theta, psi)."""
        return self.states[:, :, EULER]

    @property
    def position_error(self) -> np.ndarray:
        """(K, N, 3) position tracking error xi_d - xi (seed 2.21)."""
        return self.pos_ref - self.states[:, :, POS]
