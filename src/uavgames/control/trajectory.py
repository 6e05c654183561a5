"""Reference trajectories of seed section 2.4.3 (and take-off).

Each trajectory is a frozen dataclass called as ``traj(t)`` with ``t`` a float
or an array of shape (...,) and returning ``(pos, vel, acc)`` of shape (..., 3)
-- exact derivatives, not finite differences.

Seed trajectory (section 2.4.3): hover at the start point until
``ramp_start`` (10 s), ramp ``x_d`` linearly by the radius (1 m) over
``[ramp_start, track_start]`` ([10, 15] s), then ``x_d = r cos(w (t - t_track))``,
``y_d = r sin(w (t - t_track))`` (circle) or ``y_d = r sin(2 w (t - t_track))``
(figure-eight: "we double the value of w_t for y_d"), with ``w = 0.5 rad/s``.
The seed flies one complete figure and then holds the end point (section 2.5.1:
"after finishing the complete eight or circular figure trajectory ... the
desired position is constant"); ``loops`` sets how many.  The seed's path has
velocity jumps at 10 s, 15 s and at the end; they are kept (the velocity
reference is right-continuous).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uavgames.errors import ParameterError


def _t(t) -> np.ndarray:
    return np.asarray(t, dtype=float)


@dataclass(frozen=True)
class Hover:
    """Constant position ``(x, y, z)``."""

    position: tuple[float, float, float] = (0.0, 0.0, 1.0)
    yaw: float = 0.0

    @property
    def t_end(self) -> float:
        return 0.0

    def __call__(self, t):
        t = _t(t)
        pos = np.broadcast_to(np.asarray(self.position, float), t.shape + (3,)).copy()
        return pos, np.zeros_like(pos), np.zeros_like(pos)


@dataclass(frozen=True)
class Takeoff:
    """Climb from ``z0`` to ``z1`` above ``(x, y)`` along a quintic (zero velocity
    and acceleration at both ends) starting at ``t0`` and lasting ``duration``."""

    z0: float = 0.0
    z1: float = 1.0
    duration: float = 4.0
    t0: float = 0.0
    xy: tuple[float, float] = (0.0, 0.0)
    yaw: float = 0.0

    def __post_init__(self) -> None:
        if not self.duration > 0:
            raise ParameterError(f"take-off duration must be > 0 s, got {self.duration}")

    @property
    def t_end(self) -> float:
        return self.t0 + self.duration

    def __call__(self, t):
        t = _t(t)
        s = np.clip((t - self.t0) / self.duration, 0.0, 1.0)
        inside = (t > self.t0) & (t < self.t0 + self.duration)
        h = self.z1 - self.z0
        pos = np.zeros(t.shape + (3,))
        vel = np.zeros_like(pos)
        acc = np.zeros_like(pos)
        pos[..., 0], pos[..., 1] = self.xy
        pos[..., 2] = self.z0 + h * (10 * s**3 - 15 * s**4 + 6 * s**5)
        vel[..., 2] = np.where(inside, h * (30 * s**2 - 60 * s**3 + 30 * s**4) / self.duration, 0.0)
        acc[..., 2] = np.where(inside, h * (60 * s - 180 * s**2 + 120 * s**3) / self.duration**2, 0.0)
        return pos, vel, acc


@dataclass(frozen=True)
class SeedPath:
    """Circle or figure-eight of seed section 2.4.3 at constant height ``z``.

    Parameters
    ----------
    shape : {"circle", "figure8"}
    radius : float
        r [m]; the seed's ramp of "1 m" equals the radius.
    omega : float
        w_t [rad/s]; seed 0.5.
    z : float
        Height [m].
    ramp_start, track_start : float
        Start of the x ramp and of the periodic part [s]; seed 10 and 15.
    loops : float
        Number of periods 2 pi / w flown before holding the end point.
    center : (float, float)
        Centre of the circle / figure-eight.
    yaw : float
        Commanded yaw psi_d (the seed sets "an arbitrary constant").
    """

    shape: str = "circle"
    radius: float = 1.0
    omega: float = 0.5
    z: float = 1.0
    ramp_start: float = 10.0
    track_start: float = 15.0
    loops: float = 1.0
    center: tuple[float, float] = (0.0, 0.0)
    yaw: float = 0.0

    def __post_init__(self) -> None:
        if self.shape not in ("circle", "figure8"):
            raise ParameterError(f"shape must be 'circle' or 'figure8', got {self.shape!r}")
        if not (self.omega > 0 and self.radius > 0 and self.loops > 0):
            raise ParameterError("radius, omega and loops must be > 0")
        if not self.track_start > self.ramp_start:
            raise ParameterError(f"track_start ({self.track_start}) must be later than ramp_start ({self.ramp_start})")

    @property
    def period(self) -> float:
        return 2.0 * np.pi / self.omega

    @property
    def t_end(self) -> float:
        """Time at which the periodic part ends and the end point is held."""
        return self.track_start + self.loops * self.period

    def __call__(self, t):
        t = _t(t)
        r, w = self.radius, self.omega
        wy = 2.0 * w if self.shape == "figure8" else w
        pos = np.zeros(t.shape + (3,))
        vel = np.zeros_like(pos)
        acc = np.zeros_like(pos)
        ramp = (t >= self.ramp_start) & (t < self.track_start)
        track = (t >= self.track_start) & (t < self.t_end)
        after = t >= self.t_end
        rate = r / (self.track_start - self.ramp_start)
        tau = np.where(track, t - self.track_start, 0.0)
        tau_end = self.t_end - self.track_start
        x = np.where(ramp, rate * (t - self.ramp_start), 0.0)
        x = np.where(track, r * np.cos(w * tau), x)
        x = np.where(after, r * np.cos(w * tau_end), x)
        y = np.where(track, r * np.sin(wy * tau), 0.0)
        y = np.where(after, r * np.sin(wy * tau_end), y)
        pos[..., 0] = self.center[0] + x
        pos[..., 1] = self.center[1] + y
        pos[..., 2] = self.z
        vel[..., 0] = np.where(ramp, rate, 0.0) + np.where(track, -r * w * np.sin(w * tau), 0.0)
        vel[..., 1] = np.where(track, r * wy * np.cos(wy * tau), 0.0)
        acc[..., 0] = np.where(track, -r * w**2 * np.cos(w * tau), 0.0)
        acc[..., 1] = np.where(track, -r * wy**2 * np.sin(wy * tau), 0.0)
        return pos, vel, acc
