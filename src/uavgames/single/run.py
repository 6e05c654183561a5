"""Kind ``single``: run a validated scenario -> frozen :class:`TrackingRun`; write its files."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from uavgames.core.outputs import safe_stem
from uavgames.core.registry import Progress
from uavgames.core.result import RunResult, write_summary
from uavgames.io.mcaplog import log_path, write_mcap
from uavgames.report.figures import tracking_figures
from uavgames.sim.guard import LogFactory, StopSignal
from uavgames.sim.metrics import tracking_metrics
from uavgames.sim.fast import simulate_engine
from uavgames.sim.laws import TrackingLaw
from uavgames.sim.result import SimResult
from uavgames.single.build import Built

__all__ = ["TrackingRun", "run", "write", "write_sim_files"]


@dataclass(frozen=True, eq=False)
class TrackingRun(RunResult):
    """A single-UAV run: the scenario, its built objects, the trajectory and its metrics
    (:func:`~uavgames.sim.metrics.tracking_metrics`)."""

    sim: SimResult | None = None
    built: Built | None = None
    #: agent names used as MCAP topic prefixes and figure labels (None: uav0, uav1, ...)
    names: tuple[str, ...] | None = None


def run(scn, progress: Progress | None = None, *, stop: StopSignal | None = None,
        log: LogFactory | None = None) -> TrackingRun:
    """Build and simulate a single-UAV scenario (streaming its samples into ``log(None)`` when given;
    ending as ``interrupted`` when ``stop`` is set)."""
    b = scn.to_domain()
    sink = log(None) if log is not None else None
    law = TrackingLaw(b.reference, b.gains, b.params)
    res = simulate_engine(scn.sim.engine, b.params, b.pid, law, b.x0, b.config, progress, sink=sink, stop=stop)
    metrics = tracking_metrics(res, t_traj_end=b.trajectory.t_end, weight=b.params.weight)
    return TrackingRun(scn, res.exit_reason, res.message, metrics, sim=res, built=b)


def write_sim_files(result, out_dir: Path, *, with_log: bool = True) -> list[Path]:
    """MCAP log (unless ``with_log`` is False: it was streamed during the run) and tracking figures of
    any run that carries a quadrotor :class:`SimResult`; a run that kept no samples (``sim.sample_dt: none``)
    has neither (its metrics are in the summary)."""
    scn = result.config
    names = list(result.names) if result.names is not None else None
    paths = []
    if result.sim.t.size == 0:
        return paths
    if with_log:
        paths.append(write_mcap(result.sim, log_path(out_dir, scn.name), scenario=scn.name, agent_names=names,
                                metrics=result.metrics))
    paths += tracking_figures(result.sim, out_dir, prefix=f"{safe_stem(scn.name)}-", title=scn.title, names=names)
    return paths


def write(result: TrackingRun, out_dir: Path, *, with_log: bool = True) -> list[Path]:
    """MCAP log (unless streamed: ``with_log=False``), PNG figures (Figs 9-10 style) and
    ``<name>-summary.json`` into ``out_dir``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    return write_sim_files(result, out_dir, with_log=with_log) + [write_summary(result, out_dir)]
