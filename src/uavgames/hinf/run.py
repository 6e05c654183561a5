"""Kind ``hinf``: run the F-16 study -> frozen :class:`HinfStudyResult`; write Figs 20-25."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from pathlib import Path

import numpy as np

from uavgames.core.registry import Progress
from uavgames.core.result import RunResult, write_summary
from uavgames.hinf.f16_run import F16Run, f16_run
from uavgames.hinf.figures import write_f16_figures

__all__ = ["StudyOutcome", "HinfStudyResult", "run", "write", "DESIGNS"]

DESIGNS = ("nash", "alg1", "alg2", "alg3", "alg4")


class StudyOutcome(str, Enum):
    """How a design study ended.  A design that cannot be computed raises a named
    error instead, so a returned study always has every design and certificate."""

    COMPUTED = "computed"  #: every design and its certificate were computed


@dataclass(frozen=True, eq=False)
class HinfStudyResult(RunResult):
    """The F-16 study: every chapter-4 design (:class:`~uavgames.hinf.f16_run.F16Run`) and
    their certificates as metrics."""

    study: F16Run | None = None


def _metrics(study: F16Run) -> dict:
    metrics: dict = {}
    for name in DESIGNS:
        d = getattr(study, name)
        c = d.certificate
        metrics[f"{name}_max_real_eig"] = float(c.max_real_eig)
        metrics[f"{name}_stable_worst_case"] = float(c.stable_worst_case)
        metrics[f"{name}_iterations"] = float(len(d.history))
    metrics["alg3_max_abs_gain_error_vs_nash"] = float(np.max(np.abs(study.alg3.K - study.nash.K)))
    metrics["alg4_final_state_gain_error"] = float(study.alg4_error[-1])
    return metrics


def run(scn, progress: Progress | None = None) -> HinfStudyResult:
    """Every chapter-4 method on the F-16, certificates as metrics."""
    s = scn.to_domain()
    study = f16_run(t_final=s.t_final, dt=s.dt, seed=s.seed)
    if progress is not None:
        progress(1.0)
    return HinfStudyResult(scn, StudyOutcome.COMPUTED, f"all chapter-4 designs computed ({', '.join(DESIGNS)})",
                           _metrics(study), study=study)


def write(result: HinfStudyResult, out_dir: Path) -> list[Path]:
    """Figs 20-25 as PNGs and the summary."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    return list(write_f16_figures(result.study, out_dir)) + [write_summary(result, out_dir)]
