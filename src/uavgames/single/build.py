"""Scenario blocks -> domain objects, shared by every quadrotor kind (single, formation, ...)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from uavgames.control.attitude import AttitudePID
from uavgames.control.backstepping import BacksteppingGains
from uavgames.control.trajectory import Hover, SeedPath, Takeoff
from uavgames.models.layout import EULER, N_STATE, OMEGA, POS, VEL
from uavgames.models.quadrotor import QuadrotorParams
from uavgames.sim.quadsim import OffsetReference, SimConfig

__all__ = ["Built", "build", "build_trajectory", "vehicle_stack"]


def build_trajectory(tc) -> object:
    """A :class:`~uavgames.single.schema.TrajectoryConfig` -> ``Hover``, ``Takeoff`` or ``SeedPath``."""
    if tc.kind == "hover":
        return Hover(position=(tc.center[0], tc.center[1], tc.z), yaw=tc.yaw)
    if tc.kind == "takeoff":
        return Takeoff(z0=tc.takeoff_from, z1=tc.z, duration=tc.takeoff_duration, xy=tc.center, yaw=tc.yaw)
    return SeedPath(shape=tc.kind, radius=tc.radius, omega=tc.omega, z=tc.z, ramp_start=tc.ramp_start,
                    track_start=tc.track_start, loops=tc.loops, center=tc.center, yaw=tc.yaw)


def vehicle_stack(scn) -> tuple[QuadrotorParams, BacksteppingGains, AttitudePID, SimConfig]:
    """Vehicle, outer-loop gains, inner-loop PID and simulation settings of a quadrotor scenario."""
    v = scn.vehicle
    params = QuadrotorParams(mass=v.mass, arm=v.arm, k_thrust=v.k_thrust, d_drag=v.d_drag, inertia=v.inertia,
                             omega_max=float("inf") if v.omega_max is None else v.omega_max)
    gains = BacksteppingGains(K1=scn.gains.K1, K2=scn.gains.K2)
    p = scn.gains.attitude_pid
    pid = AttitudePID(P=p.P, D=p.D, I=p.I)
    s = scn.sim
    cfg = SimConfig(t_final=s.t_final, dt=s.dt, control_dt=s.control_dt, integrator=s.integrator,
                    inner_loop=s.inner_loop, sample_dt=s.sample_dt, keep_samples=s.keep_samples)
    return params, gains, pid, cfg


@dataclass(frozen=True)
class Built:
    """Everything a single-UAV scenario needs to run."""

    params: QuadrotorParams
    gains: BacksteppingGains
    pid: AttitudePID
    trajectory: object
    reference: OffsetReference
    x0: np.ndarray
    config: SimConfig


def build(scn) -> Built:
    """Domain objects of a single-UAV scenario."""
    params, gains, pid, cfg = vehicle_stack(scn)
    traj = build_trajectory(scn.trajectory)
    cfg = dataclasses.replace(cfg, t_mark=traj.t_end)  # the running metrics record the error at the path's end
    ref = OffsetReference(traj, np.zeros((1, 3)))
    x0 = np.zeros((1, N_STATE))
    x0[0, POS], x0[0, VEL] = scn.initial.position, scn.initial.velocity
    x0[0, EULER], x0[0, OMEGA] = scn.initial.euler, scn.initial.rates
    return Built(params, gains, pid, traj, ref, x0, cfg)
