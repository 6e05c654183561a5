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
from uavgames.io.scenario import FormationScenario, HinfScenario, Scenario
from uavgames.models.layout import EULER, N_STATE, OMEGA, POS, VEL
from uavgames.models.quadrotor import QuadrotorParams
from uavgames.sim.metrics import formation_metrics, tracking_metrics
from uavgames.sim.quadsim import OffsetReference, SimConfig, simulate, simulate_law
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


def _common(scn):
    v = scn.vehicle
    params = QuadrotorParams(mass=v.mass, arm=v.arm, k_thrust=v.k_thrust, d_drag=v.d_drag, inertia=v.inertia,
                             omega_max=float("inf") if v.omega_max is None else v.omega_max)
    gains = BacksteppingGains(K1=scn.gains.K1, K2=scn.gains.K2)
    p = scn.gains.attitude_pid
    pid = AttitudePID(P=p.P, D=p.D, I=p.I)
    s = scn.sim
    cfg = SimConfig(t_final=s.t_final, dt=s.dt, control_dt=s.control_dt, integrator=s.integrator,
                    inner_loop=s.inner_loop)
    return params, gains, pid, cfg


def build(scn: Scenario) -> Built:
    """Objects of a single-UAV scenario."""
    params, gains, pid, cfg = _common(scn)
    traj = build_trajectory(scn.trajectory)
    ref = OffsetReference(traj, np.zeros((1, 3)))
    x0 = np.zeros((1, N_STATE))
    x0[0, POS], x0[0, VEL] = scn.initial.position, scn.initial.velocity
    x0[0, EULER], x0[0, OMEGA] = scn.initial.euler, scn.initial.rates
    return Built(params, gains, pid, traj, ref, x0, cfg)


@dataclass(frozen=True)
class BuiltFormation:
    """Everything a formation scenario needs to run."""

    params: QuadrotorParams
    gains: BacksteppingGains
    pid: AttitudePID
    trajectory: object
    formation: object
    law: object
    x0: np.ndarray
    config: SimConfig
    names: list[str]


def build_formation(scn: FormationScenario) -> BuiltFormation:
    """Objects of a formation scenario: leader (row 0) and followers (rows 1..N)."""
    from uavgames.formation.consensus import Formation
    from uavgames.formation.law import FormationLaw
    from uavgames.formation.links import DelaySpec, LossSpec
    from uavgames.graphs import Digraph

    params, gains, pid, cfg = _common(scn)
    traj = build_trajectory(scn.leader)
    form = Formation(Digraph(scn.graph.adjacency, scn.graph.pinning), np.asarray(scn.offsets, float), gains)
    d, lo, li = scn.links.delay, scn.links.loss, scn.links
    delay = DelaySpec(tau=d.tau, kind=d.kind, per_link=None if d.per_link is None else np.asarray(d.per_link),
                      leader=None if d.leader is None else np.asarray(d.leader), amplitude=d.amplitude,
                      period=d.period)
    loss = LossSpec(kind=lo.kind, p=lo.p, p_gb=lo.p_gb, p_bg=lo.p_bg, loss_good=lo.loss_good, loss_bad=lo.loss_bad)
    law = FormationLaw(form, traj, params, delay=delay, loss=loss, packet_period=li.packet_period,
                       rng=np.random.default_rng(li.seed), leader_accel=li.leader_accel)
    n = form.n
    x0 = np.zeros((n + 1, N_STATE))
    x0[:, POS] = np.asarray(scn.initial.leader_position) + form.node_offsets
    if scn.initial.follower_error is not None:
        x0[1:, POS] += np.asarray(scn.initial.follower_error)
    names = ["leader"] + [f"follower{i}" for i in range(1, n + 1)]
    return BuiltFormation(params, gains, pid, traj, form, law, x0, cfg, names)


def seed_form_run(scn: FormationScenario, b: BuiltFormation):
    """The seed's linear error equation (2.48) / (2.52) from the initial formation error."""
    from uavgames.analysis.delay import formation_matrix
    from uavgames.formation.consensus import consensus_errors_kron
    from uavgames.sim.dde import simulate_dde

    sf = scn.seed_form
    Jc = formation_matrix(b.formation.graph, b.gains)
    e_p, e_v = consensus_errors_kron(b.formation, b.x0[1:, POS], b.x0[1:, VEL], b.x0[0, POS], b.x0[0, VEL])
    x0 = np.concatenate([e_p.reshape(-1), e_v.reshape(-1)])
    return simulate_dde(Jc, sf.beta * Jc, sf.tau, x0, sf.t_final, dt=min(0.01, scn.sim.control_dt * 5),
                        distributed=sf.form == "distributed")


def simulate_scenario(scn, progress=None):
    """Build and simulate; the returned result carries its metrics."""
    if isinstance(scn, FormationScenario):
        b = build_formation(scn)
        res = simulate_law(b.params, b.pid, b.law, b.x0, b.config, progress=progress)
        res.metrics = {**tracking_metrics(res, weight=b.params.weight), **formation_metrics(res)}
        if scn.seed_form.enabled:
            dde = seed_form_run(scn, b)
            nrm = np.linalg.norm(dde.x, axis=1)
            res.metrics.update({
                "seed_form_tau_s": scn.seed_form.tau, "seed_form_beta": scn.seed_form.beta,
                "seed_form_initial_error_norm": float(nrm[0]), "seed_form_final_error_norm": float(nrm[-1]),
                "seed_form_diverged": float(dde.diverged),
            })
            rate = dde.growth_rate()
            if np.isfinite(rate):  # undefined (omitted) when the error is identically zero
                res.metrics["seed_form_growth_rate_per_s"] = rate
            res.seed_form = dde
        return res, b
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


def write_outputs(result: SimResult, scn, out_dir: Path, names: list[str] | None = None) -> list[str]:
    """MCAP log, PNG figures and summary.json into ``out_dir`` (created)."""
    from uavgames.io.mcaplog import write_mcap
    from uavgames.report.figures import formation_figures, tracking_figures

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    title = f"{scn.name} ({scn.seed_figure})" if scn.seed_figure else scn.name
    paths = [write_mcap(result, out_dir / f"{scn.name}.mcap", scenario=scn.name, agent_names=names)]
    paths += tracking_figures(result, out_dir, prefix=f"{scn.name}-", title=title, names=names)
    if isinstance(scn, FormationScenario):
        paths += formation_figures(result, out_dir, prefix=f"{scn.name}-", title=title, names=names)
    summary = out_dir / f"{scn.name}-summary.json"
    payload = {"scenario": scn.name, "exit_reason": result.exit_reason.value, "message": result.message,
               "metrics": result.metrics, "scenario_config": scn.model_dump(mode="json")}
    summary.write_text(json.dumps(payload, indent=2))
    paths.append(summary)
    return [str(p) for p in paths]


@dataclass
class HinfRunOutput:
    """Outcome of the F-16 study (no time simulation of quadrotors)."""

    scenario: str
    metrics: dict
    outputs: list[str] = field(default_factory=list)

    def summary(self) -> dict:
        return {"scenario": self.scenario, "exit_reason": "finished", "message": "all chapter-4 designs computed",
                "metrics": self.metrics, "outputs": self.outputs}


def run_hinf(scn: HinfScenario, out_dir: Path | None = None) -> HinfRunOutput:
    """Every chapter-4 method on the F-16, certificates as metrics, Figs 20-25 as PNGs."""
    from uavgames.hinf.f16_run import f16_run
    from uavgames.hinf.figures import write_f16_figures

    run = f16_run(t_final=scn.t_final, dt=scn.dt, seed=scn.seed)
    metrics: dict = {}
    for name in ("nash", "alg1", "alg2", "alg3", "alg4"):
        d = getattr(run, name)
        c = d.certificate
        metrics[f"{name}_max_real_eig"] = float(c.max_real_eig)
        metrics[f"{name}_stable_worst_case"] = float(c.stable_worst_case)
        metrics[f"{name}_iterations"] = float(len(d.history))
    metrics["alg3_max_abs_gain_error_vs_nash"] = float(np.max(np.abs(run.alg3.K - run.nash.K)))
    metrics["alg4_final_state_gain_error"] = float(run.alg4_error[-1])
    outputs: list[str] = []
    if out_dir is not None:
        out_dir = Path(out_dir)
        outputs = [str(p) for p in write_f16_figures(run, out_dir)]
        summary = out_dir / f"{scn.name}-summary.json"
        summary.write_text(json.dumps({"scenario": scn.name, "metrics": metrics}, indent=2))
        outputs.append(str(summary))
    return HinfRunOutput(scn.name, metrics, outputs)


def run_scenario(scn, out_dir: Path | None = None, progress=None):
    if isinstance(scn, HinfScenario):
        return run_hinf(scn, out_dir)
    res, b = simulate_scenario(scn, progress=progress)
    names = getattr(b, "names", None)
    outputs = write_outputs(res, scn, out_dir, names) if out_dir is not None else []
    return RunOutput(scn.name, res, outputs)
