"""Schema of kind ``single`` (one quadrotor tracking a path, seed Figs 9-10) and the
vehicle / gains / trajectory / sim blocks that every quadrotor kind reuses."""

from __future__ import annotations

from typing import Literal

from pydantic import model_validator

from uavgames.single.build import Built, build
from uavgames.constants import G
from uavgames.core.schema import (Bool, FiniteFloat, Model, NonNegFloat, NonNegVec3, PosFloat, PosVec3, ScenarioHeader, Vec3,
                                  no_effect)

__all__ = ["VehicleConfig", "PIDConfig", "GainsConfig", "TrajectoryConfig", "InitialConfig", "SimSettings",
           "SingleScenario"]


class VehicleConfig(Model):
    """Quadrotor constants (seed section 2.4.3); see :class:`~uavgames.models.quadrotor.QuadrotorParams`."""

    mass: PosFloat = 0.467
    arm: PosFloat = 0.1785
    k_thrust: PosFloat = 8e-6
    d_drag: PosFloat = 2e-7
    inertia: PosVec3 = (2.24e-3, 2.99e-3, 4.80e-3)
    omega_max: PosFloat | None = None

    @model_validator(mode="after")
    def _can_lift(self) -> "VehicleConfig":
        if self.omega_max is not None:
            lift, weight = 4.0 * self.k_thrust * self.omega_max**2, self.mass * G
            if not lift > weight:
                raise ValueError(f"the vehicle cannot lift itself: 4 k omega_max^2 = {lift:.4g} N is not above its "
                                 f"weight m g = {weight:.4g} N (2.20); raise omega_max above "
                                 f"{(weight / (4.0 * self.k_thrust)) ** 0.5:.1f} rad/s or lower the mass")
        return self


class PIDConfig(Model):
    """Attitude PID gains (2.15), seed Table 1 (roll, pitch, yaw)."""

    P: NonNegVec3 = (6.42, 6.42, 4.82)
    D: NonNegVec3 = (5.54, 5.54, 7.89)
    I: NonNegVec3 = (1.85, 1.85, 0.11)


class GainsConfig(Model):
    """Backstepping gains K1, K2 (diagonals) of (2.22) and the attitude PID."""

    K1: PosVec3 = (2.0, 2.0, 3.0)
    K2: PosVec3 = (1.5, 1.5, 3.0)
    attitude_pid: PIDConfig = PIDConfig()


class TrajectoryConfig(Model):
    """Reference trajectory: ``hover``, ``takeoff``, ``circle`` or ``figure8``."""

    kind: Literal["hover", "takeoff", "circle", "figure8"] = "circle"
    z: FiniteFloat = 1.0
    radius: PosFloat = 1.0
    omega: PosFloat = 0.5
    ramp_start: NonNegFloat = 10.0
    track_start: NonNegFloat = 15.0
    loops: PosFloat = 1.0
    center: tuple[FiniteFloat, FiniteFloat] = (0.0, 0.0)
    yaw: FiniteFloat = 0.0
    takeoff_from: FiniteFloat = 0.0
    takeoff_duration: PosFloat = 4.0

    @model_validator(mode="after")
    def _times(self) -> "TrajectoryConfig":
        path = ("radius", "omega", "ramp_start", "track_start", "loops")
        takeoff = ("takeoff_from", "takeoff_duration")
        if self.kind == "hover":
            no_effect(self, path + takeoff, "", "with kind: hover (circle and figure8 use the path fields, "
                      "takeoff uses takeoff_from and takeoff_duration)")
        elif self.kind == "takeoff":
            no_effect(self, path, "", "with kind: takeoff (circle and figure8 use them)")
        else:
            no_effect(self, takeoff, "", f"with kind: {self.kind} (kind: takeoff uses them)")
        if self.kind in ("circle", "figure8") and not self.track_start > self.ramp_start:
            raise ValueError(f"track_start ({self.track_start}) must be later than ramp_start ({self.ramp_start})")
        return self


class InitialConfig(Model):
    """Initial state of the vehicle (Earth frame, z up)."""

    position: Vec3 = (0.0, 0.0, 1.0)
    velocity: Vec3 = (0.0, 0.0, 0.0)
    euler: Vec3 = (0.0, 0.0, 0.0)
    rates: Vec3 = (0.0, 0.0, 0.0)


class SimSettings(Model):
    """Fixed-step simulation settings (see :class:`~uavgames.sim.quadsim.SimConfig`)."""

    t_final: PosFloat = 40.0
    dt: PosFloat = 0.002
    control_dt: PosFloat = 0.002
    integrator: Literal["rk4", "euler"] = "rk4"
    inner_loop: Literal["pid", "ideal"] = "pid"
    #: ``auto``: the compiled fast path (uavgames.sim.fast) where it runs the configuration (rk4), else the
    #: numpy reference; ``fast``: the fast path or an error; ``reference``: numpy
    engine: Literal["auto", "fast", "reference"] = "auto"
    #: store a sample every sample_dt seconds (a whole multiple of control_dt dividing t_final); null: every
    #: control period (what the figures and logs show by default); none: no time series, metrics only
    sample_dt: PosFloat | Literal["none"] | None = None
    #: false: the samples stream into the run's MCAP log and are not kept in memory (no figures; memory does
    #: not grow with the run's length on the fast path)
    keep_samples: Bool = True

    @model_validator(mode="after")
    def _engine(self) -> "SimSettings":
        if self.engine == "fast" and self.integrator != "rk4":
            raise ValueError(f"sim.engine: fast integrates with rk4, not {self.integrator}; use sim.engine: auto "
                             "or reference")
        return self


class SingleScenario(ScenarioHeader):
    """A single-UAV tracking scenario (seed Figs 9-10)."""

    kind: Literal["single"] = "single"
    vehicle: VehicleConfig = VehicleConfig()
    gains: GainsConfig = GainsConfig()
    trajectory: TrajectoryConfig = TrajectoryConfig()
    initial: InitialConfig = InitialConfig()
    sim: SimSettings = SimSettings()

    def to_domain(self) -> Built:
        """Vehicle, gains, PID, trajectory, reference, initial state and :class:`SimConfig`."""
        return build(self)


SCHEMA = SingleScenario  #: the scenario model of kind ``single`` (read by ``core.registry.kind_schema``)
