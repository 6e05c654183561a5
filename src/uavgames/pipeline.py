"""Scenario -> built objects -> simulation -> result -> writers.

Data flows one way (docs/architecture.md): :func:`build` turns a validated
:class:`~uavgames.io.scenario.Scenario` into plant, controllers, reference and
settings; :func:`simulate_scenario` runs it and attaches metrics;
:func:`write_outputs` writes the MCAP log, PNG figures and a summary JSON from
the result without computing anything new.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from uavgames.control.attitude import AttitudePID
from uavgames.control.backstepping import BacksteppingGains
from uavgames.control.trajectory import Hover, SeedPath, Takeoff
from uavgames.io.scenario import Scenario
from uavgames.models.layout import EULER, N_STATE, OMEGA, POS, VEL
from uavgames.models.quadrotor import QuadrotorParams
from uavgames.sim.metrics import tracking_metrics
from uavgames.sim.quadsim import OffsetReference, SimConfig, simulate
from uavgames.sim.result import SimResult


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


def build_trajectory(tc) -> object:
    if tc.kind == "hover":
        return Hover(position=(tc.center[0], tc.center[1], tc.z), yaw=tc.yaw)
    if tc.kind == "takeoff":
        return Takeoff(z0=tc.takeoff_from, z1=tc.z, duration=tc.takeoff_duration, xy=tc.center, yaw=tc.yaw)
    return SeedPath(shape=tc.kind, radius=tc.radius, omega=tc.omega, z=tc.z, ramp_start=tc.ramp_start,
                    track_start=tc.track_start, loops=tc.loops, center=tc.center, yaw=tc.yaw)


def build(scn: Scenario) -> Built:
    v = scn.vehicle
    params = QuadrotorParams(mass=v.mass, arm=v.arm, k_thrust=v.k_thrust, d_drag=v.d_drag, inertia=v.inertia,
                             omega_max=float("inf") if v.omega_max is None else v.omega_max)
    gains = BacksteppingGains(K1=scn.gains.K1, K2=scn.gains.K2)
    p = scn.gains.attitude_pid
    pid = AttitudePID(P=p.P, D=p.D, I=p.I)
    traj = build_trajectory(scn.trajectory)
    ref = OffsetReference(traj, np.zeros((1, 3)))
    x0 = np.zeros((1, N_STATE))
    x0[0, POS], x0[0, VEL] = scn.initial.position, scn.initial.velocity
    x0[0, EULER], x0[0, OMEGA] = scn.initial.euler, scn.initial.rates
    s = scn.sim
    cfg = SimConfig(t_final=s.t_final, dt=s.dt, control_dt=s.control_dt, integrator=s.integrator,
                    inner_loop=s.inner_loop)
    return Built(params, gains, pid, traj, ref, x0, cfg)


def simulate_scenario(scn: Scenario, progress=None) -> tuple[SimResult, Built]:
    """Build and simulate; the returned result carries its metrics."""
    b = build(scn)
    res = simulate(b.params, b.gains, b.pid, b.reference, b.x0, b.config, progress=progress)
    res.metrics = tracking_metrics(res, t_traj_end=b.trajectory.t_end, weight=b.params.weight)
    return res, b


@dataclass
class RunOutput:
    scenario: str
    result: SimResult
    outputs: list[str] = field(default_factory=list)

    def summary(self) -> dict:
        return {
            "scenario": self.scenario,
            "exit_reason": self.result.exit_reason.value,
            "message": self.result.message,
            "metrics": self.result.metrics,
            "outputs": self.outputs,
        }


def write_outputs(result: SimResult, scn: Scenario, out_dir: Path) -> list[str]:
    """MCAP log, PNG figures and summary.json into ``out_dir`` (created)."""
    from uavgames.io.mcaplog import write_mcap
    from uavgames.report.figures import tracking_figures

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [write_mcap(result, out_dir / f"{scn.name}.mcap", scenario=scn.name)]
    paths += tracking_figures(result, out_dir, prefix=f"{scn.name}-", title=f"{scn.name} ({scn.seed_figure})")
    summary = out_dir / f"{scn.name}-summary.json"
    payload = {"scenario": scn.name, "exit_reason": result.exit_reason.value, "message": result.message,
               "metrics": result.metrics, "scenario_config": scn.model_dump(mode="json")}
    summary.write_text(json.dumps(payload, indent=2))
    paths.append(summary)
    return [str(p) for p in paths]


def run_scenario(scn: Scenario, out_dir: Path | None = None, progress=None) -> RunOutput:
    res, _ = simulate_scenario(scn, progress=progress)
    outputs = write_outputs(res, scn, out_dir) if out_dir is not None else []
    return RunOutput(scn.name, res, outputs)
