"""Kind ``formation``: run -> frozen :class:`FormationRun` (quadrotors and, optionally, the
seed's linear error equation (2.48)/(2.52) alongside); write its files."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from uavgames.core.outputs import safe_stem
from uavgames.core.registry import Progress
from uavgames.core.result import write_summary
from uavgames.delay import DDEResult, simulate_dde
from uavgames.formation.build import BuiltFormation
from uavgames.formation.consensus import consensus_errors_kron
from uavgames.formation.matrices import formation_matrix
from uavgames.models.layout import POS, VEL
from uavgames.report.figures import formation_figures
from uavgames.sim.guard import LogFactory, StopSignal
from uavgames.sim.metrics import formation_metrics, tracking_metrics
from uavgames.errors import UnsupportedError
from uavgames.sim.fast import check_supported, simulate_engine, simulate_many_fast
from uavgames.single.run import TrackingRun, write_sim_files

__all__ = ["FormationRun", "run", "run_many", "write", "seed_form_run"]


@dataclass(frozen=True, eq=False)
class FormationRun(TrackingRun):
    """A formation run: the quadrotors' :class:`~uavgames.sim.result.SimResult` (row 0 the
    leader), tracking + formation metrics, and the seed-form companion run (or None)."""

    seed_form: DDEResult | None = None


def seed_form_run(scn, b: BuiltFormation) -> DDEResult:
    """The seed's linear error equation (2.48) / (2.52) from the initial formation error."""
    sf = scn.seed_form
    Jc = formation_matrix(b.formation.graph, b.gains)
    e_p, e_v = consensus_errors_kron(b.formation, b.x0[1:, POS], b.x0[1:, VEL], b.x0[0, POS], b.x0[0, VEL])
    x0 = np.concatenate([e_p.reshape(-1), e_v.reshape(-1)])
    return simulate_dde(Jc, sf.beta * Jc, sf.tau, x0, sf.t_final, dt=min(0.01, scn.sim.control_dt * 5),
                        distributed=sf.form == "distributed")


def _seed_form_metrics(scn, dde: DDEResult) -> dict:
    nrm = np.linalg.norm(dde.x, axis=1)
    out = {"seed_form_tau_s": scn.seed_form.tau, "seed_form_beta": scn.seed_form.beta,
           "seed_form_initial_error_norm": float(nrm[0]), "seed_form_final_error_norm": float(nrm[-1]),
           "seed_form_diverged": float(dde.diverged)}
    rate = dde.growth_rate()
    if np.isfinite(rate):  # undefined (omitted) when the error is identically zero
        out["seed_form_growth_rate_per_s"] = rate
    return out


def _finish(scn, b: BuiltFormation, res, stop: StopSignal | None = None) -> FormationRun:
    """Metrics (and the seed-form companion run) of a simulated formation."""
    metrics = {**tracking_metrics(res, weight=b.params.weight), **formation_metrics(res)}
    dde = None
    if scn.seed_form.enabled and not (stop is not None and stop.is_set()):
        dde = seed_form_run(scn, b)
        metrics.update(_seed_form_metrics(scn, dde))
    return FormationRun(scn, res.exit_reason, res.message, metrics, sim=res, built=b, names=b.names, seed_form=dde)


def run(scn, progress: Progress | None = None, *, stop: StopSignal | None = None,
        log: LogFactory | None = None) -> FormationRun:
    """Build and simulate a formation scenario (and its seed form when ``seed_form.enabled``), streaming the
    quadrotors' samples into ``log(names)`` when given and ending as ``interrupted`` when ``stop`` is set."""
    b = scn.to_domain()
    sink = log(list(b.names)) if log is not None else None
    res = simulate_engine(scn.sim.engine, b.params, b.pid, b.law, b.x0, b.config, progress, sink=sink, stop=stop)
    return _finish(scn, b, res, stop)


def run_many(scenarios: list) -> list[FormationRun]:
    """Formation scenarios -> their runs, in order, each equal to ``run(scenario)``: those the fast path takes
    and that share vehicle, PID, simulation settings and link periods run as one batch in one compiled kernel
    (:func:`uavgames.sim.fast.simulate_many_fast`); the others run one by one."""
    built = [s.to_domain() for s in scenarios]
    out: list[FormationRun | None] = [None] * len(scenarios)
    batches: dict[str, list[int]] = {}
    for i, (scn, b) in enumerate(zip(scenarios, built)):
        try:
            fast_ok = scn.sim.engine != "reference" and (check_supported(b.law, b.config) is None)
        except UnsupportedError:
            if scn.sim.engine == "fast":
                raise
            fast_ok = False
        if not fast_ok:
            out[i] = run(scn)
            continue
        key = repr((b.params, b.pid, b.config, b.law.packet_period,
                    b.law.delay.period if b.law.delay.kind == "sinusoid" else None))
        batches.setdefault(key, []).append(i)
    for idx in batches.values():
        first = built[idx[0]]
        results = simulate_many_fast(first.params, first.pid, [built[i].law for i in idx], [built[i].x0 for i in idx],
                                     first.config)
        for i, res in zip(idx, results):
            out[i] = _finish(scenarios[i], built[i], res)
    return out


def write(result: FormationRun, out_dir: Path, *, with_log: bool = True) -> list[Path]:
    """MCAP log (unless streamed: ``with_log=False``), tracking and formation figures (Figs 6-8, 12-15
    style) and the summary."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    scn = result.config
    paths = write_sim_files(result, out_dir, with_log=with_log)
    if result.sim.t.size:  # sim.sample_dt: none keeps no time series to plot
        paths += formation_figures(result.sim, out_dir, prefix=f"{safe_stem(scn.name)}-", title=scn.title,
                                   names=list(result.names), seed_form=result.seed_form)
    return paths + [write_summary(result, out_dir)]
