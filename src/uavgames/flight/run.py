"""Kind ``flight``: fly -> frozen :class:`FlightRun`; write its log, report and summary.

The master writes its MCAP log while it flies (crash-safe); :func:`run` points it at a private
temporary folder (removed when the process exits) and :func:`write` copies the finished log into the
output folder.
"""

from __future__ import annotations

import atexit
import shutil
import tempfile
from dataclasses import dataclass
from enum import Enum
from pathlib import Path

from uavgames.core.jsonio import write_json
from uavgames.core.outputs import atomic_path, inside, output_errors, safe_stem
from uavgames.core.registry import Progress
from uavgames.core.result import RunResult, write_summary
from uavgames.flight.master import FlightReport, fly

__all__ = ["FlightExit", "FlightRun", "run", "write"]


class FlightExit(str, Enum):
    LANDED = "landed"  #: every vehicle flew and ended in IDLE
    TIME_LIMIT = "time_limit"  #: 30 s after the path's end some vehicle was still airborne
    INTERRUPTED = "interrupted"  #: SIGINT / SIGTERM: every vehicle was landed


@dataclass(frozen=True, eq=False)
class FlightRun(RunResult):
    """Metrics: ``all_idle``, ``n_vehicles``, ``failsafe_events``, ``max_formation_rms_error_m``
    (followers, along TRACK_PATH), ``max_setpoints_lost_fraction`` (over the vehicles whose final counters
    arrived; ``None`` when none did), ``tick_period_p50_ms`` /
    ``tick_period_p99_ms`` / ``tick_compute_p50_ms`` / ``tick_compute_p99_ms`` (flight time),
    ``t_end_s``."""

    report: FlightReport | None = None
    log_file: Path | None = None


def _metrics(rep: FlightReport) -> dict:
    d = rep.to_dict()
    rms = [v["formation_rms_error_m"] for v in d["vehicles"][1:] if v["formation_rms_error_m"] is not None]
    lost = [v["link"]["setpoints_lost"] / v["link"]["setpoints_sent"] for v in d["vehicles"]
            if v["link"].get("counters_final") and v["link"]["setpoints_sent"]]  # final counts only
    t = d["tick"]
    return {"all_idle": all(v["final_state"] == "IDLE" for v in d["vehicles"]), "n_vehicles": len(d["vehicles"]),
            "failsafe_events": sum(len(v["failsafes"]) for v in d["vehicles"]),
            "max_formation_rms_error_m": max(rms) if rms else None,
            "max_setpoints_lost_fraction": max(lost) if lost else None,
            "tick_period_p50_ms": t["period_p50_ms"], "tick_period_p99_ms": t["period_p99_ms"],
            "tick_compute_p50_ms": t["compute_p50_ms"], "tick_compute_p99_ms": t["compute_p99_ms"],
            "t_end_s": d["t_end_s"]}


def run(scn, progress: Progress | None = None, *, stop=None) -> FlightRun:
    tmp = Path(tempfile.mkdtemp(prefix="uavgames-flight-"))
    atexit.register(shutil.rmtree, tmp, True)  # the log stays readable for every write() of this result
    rep = fly(scn.formation_scenario(), scn.options(tmp), progress, stop=stop)
    reason = FlightExit(rep.exit_reason)
    message = {FlightExit.LANDED: "every vehicle landed", FlightExit.TIME_LIMIT: "time limit with vehicles airborne",
               FlightExit.INTERRUPTED: "interrupted: every vehicle was landed"}[reason]
    return FlightRun(scn, reason, message, _metrics(rep), report=rep, log_file=Path(rep.log))


def write(result: FlightRun, out_dir: Path) -> list[Path]:
    """``<name>-flight.mcap`` (the master's log), ``<name>-flight.json`` (the full report), the summary."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    stem = safe_stem(result.config.name)
    log = inside(out_dir, f"{stem}-flight.mcap")
    with output_errors(log), atomic_path(log) as tmp:
        shutil.copyfile(result.log_file, tmp)
    report = write_json(inside(out_dir, f"{stem}-flight.json"), result.report.to_dict())
    return [log, report, write_summary(result, out_dir)]
