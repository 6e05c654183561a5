"""The outer loops the simulator runs: a :class:`Reference` (each agent's path), the
:class:`ForceLaw` protocol (any outer loop, e.g. the formation law) and :class:`TrackingLaw`
(backstepping (2.22) on a reference), with the shape checks that name both shapes.

The simulator (:mod:`uavgames.sim.quadsim`) imports these; they can be imported from either module.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from uavgames.control.backstepping import BacksteppingGains, desired_force
from uavgames.errors import ShapeError
from uavgames.models.layout import N_STATE, POS, VEL
from uavgames.models.quadrotor import QuadrotorParams

__all__ = ["Reference", "OffsetReference", "ForceLaw", "TrackingLaw", "check_law_output"]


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


class ForceLaw(Protocol):
    """Outer loop of the cascade: called once per control step, in time order,
    with the plant states ``x`` (batch + (12,)); returns the desired force F_d
    (batch + (3,)), the position and velocity each agent is meant to have
    (for logging and metrics) and the commanded yaw (batch).  A law may keep
    memory between calls (communication buffers); ``start`` is called first."""

    def start(self, times: np.ndarray, batch: tuple[int, ...]) -> None: ...

    def __call__(self, k: int, t: float, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]: ...


def _check_reference_shapes(pos, yaw, batch: tuple[int, ...], what: str) -> None:
    n = math.prod(batch)
    if np.size(pos) != 3 * n or np.size(yaw) != n:
        raise ShapeError(f"{what} gives positions of shape {np.shape(pos)} and yaw of shape {np.shape(yaw)} for "
                         f"states of shape {batch + (N_STATE,)}: give one reference row per agent "
                         f"({batch + (3,)} and {batch})")


@dataclass
class TrackingLaw:
    """Backstepping (2.22) of every agent on its own reference."""

    reference: Reference
    gains: BacksteppingGains
    params: QuadrotorParams

    def start(self, times: np.ndarray, batch: tuple[int, ...]) -> None:
        self._batch = batch
        self._sampled = self.reference.sample(times) if hasattr(self.reference, "sample") else None
        if self._sampled is not None:
            pos, yaw = self._sampled[0][0], self._sampled[3][0]
        else:
            pos, _, _, yaw = self.reference(float(times[0]))
        _check_reference_shapes(pos, yaw, batch, "the reference")

    def __call__(self, k: int, t: float, x: np.ndarray):
        batch = self._batch
        if self._sampled is not None:  # whole reference at once: one vectorised call
            pos_d, vel_d, acc_d, yaw_d = (a[k] for a in self._sampled)
        else:
            pos_d, vel_d, acc_d, yaw_d = self.reference(t)
        pos_d, vel_d, acc_d = (np.reshape(a, batch + (3,)) for a in (pos_d, vel_d, acc_d))
        f_d = desired_force(pos_d - x[..., POS], vel_d - x[..., VEL], acc_d, self.gains, self.params)  # (2.22)
        return f_d, pos_d, vel_d, np.reshape(yaw_d, batch)


def check_law_output(out, batch: tuple[int, ...]) -> None:
    """The first call of a ForceLaw must give arrays that fit the states (a named error, not a numpy one)."""
    f_d, pos_d, vel_d, yaw_d = out
    for name, a, shape in (("desired force", f_d, batch + (3,)), ("position", pos_d, batch + (3,)),
                           ("velocity", vel_d, batch + (3,)), ("yaw", yaw_d, batch)):
        if np.shape(a) != shape:
            raise ShapeError(f"the outer-loop law gives a {name} of shape {np.shape(a)} for states of shape "
                             f"{batch + (N_STATE,)}; expected {shape}")


