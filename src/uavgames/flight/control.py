"""What the master computes from motion-capture poses: state estimates, the chapter-2 controllers
(backstepping (2.22) for take-off / hover / landing, the formation law (2.43) for TRACK_PATH) and the
attitude/thrust set point that goes out in SET_ATTITUDE_TARGET.

The formation law runs on the master with every vehicle's latest pose (the seed's master computes
all the distributed controllers; the lossy links are the master <-> vehicle UDP links themselves).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uavgames.control.backstepping import desired_force
from uavgames.control.inversion import desired_attitude
from uavgames.flight.frames import quat_to_ned
from uavgames.formation.consensus import consensus_errors, formation_force
from uavgames.models.rotations import euler_to_quat, quat_to_euler

__all__ = ["PoseEstimator", "FormationSetpoints", "THRUST_MAX_FACTOR", "MAX_TILT", "setpoint"]

#: SET_ATTITUDE_TARGET's normalised thrust 1.0 means THRUST_MAX_FACTOR * m g (the vehicle's convention)
THRUST_MAX_FACTOR = 2.0
#: the master never asks for more tilt than this [rad] (the horizontal force is scaled down)
MAX_TILT = np.radians(30.0)


class PoseEstimator:
    """Latest motion-capture pose of one vehicle and a velocity from filtered differences.

    ``tau`` is the time constant of the first-order filter on ``(p_k - p_{k-1}) / dt`` [s], with
    ``dt`` from the poses' own time stamps; :meth:`age` is measured on the receiver's clock (the
    time of the last pose's arrival), so the two processes' clocks never need to agree.
    """

    def __init__(self, tau: float = 0.02) -> None:
        self.tau = tau
        self.t: float | None = None
        self.t_rx: float | None = None
        self.pos = np.zeros(3)
        self.vel = np.zeros(3)
        self.quat = np.array([1.0, 0.0, 0.0, 0.0])
        self.count = 0

    def update(self, t: float, pos: np.ndarray, quat_wxyz: np.ndarray, t_rx: float | None = None) -> None:
        """A pose stamped ``t`` (the sender's clock), received at ``t_rx`` (ours; default ``t``)."""
        pos = np.asarray(pos, float)
        if self.t is not None:
            dt = t - self.t
            if dt <= 0:
                return  # an old or duplicated pose (reordered datagram): ignore
            a = dt / (self.tau + dt)
            self.vel = (1 - a) * self.vel + a * (pos - self.pos) / dt
        self.t, self.pos = t, pos
        self.t_rx = t if t_rx is None else t_rx
        self.quat = np.asarray(quat_wxyz, float)
        self.count += 1

    @property
    def euler(self) -> np.ndarray:
        """ZYX Euler angles of the last pose (computed on demand: poses arrive at 100 Hz per vehicle)."""
        return quat_to_euler(self.quat)

    def age(self, t_now: float) -> float:
        """Time since the last pose arrived, on the receiver's clock (inf before the first)."""
        return float("inf") if self.t_rx is None else t_now - self.t_rx


def setpoint(force: np.ndarray, yaw: float, mass: float, g: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Desired forces (..., 3) (z-up, N) -> (NED quaternions [w, x, y, z] (..., 4), normalised thrusts (...),
    z-up Euler set points (..., 3)), all vehicles at once.

    The vertical force is kept at or above 0.2 m g and the tilt at or below :data:`MAX_TILT` (the
    horizontal part is scaled down), so (2.10)-(2.12) always have a solution."""
    f = np.array(force, float)
    f[..., 2] = np.maximum(f[..., 2], 0.2 * mass * g)
    horiz = np.hypot(f[..., 0], f[..., 1])
    lim = f[..., 2] * np.tan(MAX_TILT)
    scale = np.where(horiz > lim, lim / np.maximum(horiz, 1e-300), 1.0)
    f[..., :2] *= scale[..., None]
    eta, mu, _ = desired_attitude(f, yaw, _Params(mass, g))
    q = quat_to_ned(euler_to_quat(eta))
    return q, np.clip(mu / (THRUST_MAX_FACTOR * mass * g), 0.0, 1.0), eta


@dataclass(frozen=True)
class _Params:
    """The two constants :func:`desired_attitude` reads (``mass``, ``g``) and ``weight``."""

    mass: float
    g: float

    @property
    def weight(self) -> float:
        return self.mass * self.g


class FormationSetpoints:
    """The chapter-2 controllers of a built formation scenario (leader = agent 0)."""

    def __init__(self, built) -> None:
        self.b = built
        f = built.formation
        self.edges = f.edges()
        self.scatter = self.edges.scatter()
        self.deg = self.edges.weighted_in_degree()
        self.offsets = np.vstack([np.zeros(3), np.asarray(f.offsets, float)])  # (N+1, 3)
        self.yaw = float(getattr(built.trajectory, "yaw", 0.0))

    @property
    def n_agents(self) -> int:
        return self.offsets.shape[0]

    def hover_points(self) -> np.ndarray:
        """Where each vehicle hovers before TRACK_PATH: the formation at the leader's path start."""
        p0, _, _ = self.b.trajectory(np.array([0.0]))
        return p0[0][None, :] + self.offsets

    def track(self, pos, vel, ref_pos, ref_vel, ref_acc) -> np.ndarray:
        """Backstepping (2.22) towards a reference, (..., 3)."""
        return desired_force(np.asarray(ref_pos) - pos, np.asarray(ref_vel) - vel, np.asarray(ref_acc, float),
                             self.b.gains, self.b.params)

    def formation(self, tau: float, pos: np.ndarray, vel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Forces of all agents at path time ``tau``: leader (2.22) on the path, followers (2.43) from the
        others' current estimates.  Returns ``(forces (N+1, 3), formation targets (N+1, 3))``."""
        p, v, a = (x[0] for x in self.b.trajectory(np.array([tau])))
        e_p, e_v = consensus_errors(self.b.formation, self.edges, self.scatter, self.deg, pos, vel)
        out = np.empty_like(pos)
        out[0] = self.track(pos[0], vel[0], p, v, a)
        out[1:] = formation_force(e_p, e_v, a, self.b.gains, self.b.params)
        return out, pos[0] + self.offsets
