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

    def __post_init__(self) -> None:
        n = self.states.shape[1]
        if self.agent_exit is None:
            object.__setattr__(self, "agent_exit", np.full(n, self.exit_reason.value))
        if self.agent_t_end is None:
            object.__setattr__(self, "agent_t_end", np.full(n, float(self.t[-1])))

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
