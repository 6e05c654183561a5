"""``uavgames reproduce`` rows of kind ``flight`` (seed section 2.4.1)."""

from __future__ import annotations

from typing import Callable

from uavgames.core.registry import run_builtin
from uavgames.core.verdict import Row, verdict

__all__ = ["ROWS"]

SCENARIO = "fly-formation-directed-loss10"


def _num(v, spec: str, scale: float = 1.0) -> str:
    """A metric for the row's text; a metric the run could not measure (None) reads "n/a"."""
    return "n/a" if v is None else format(scale * v, spec)


def row_loss() -> Row:
    r = run_builtin(SCENARIO)
    m = r.metrics
    measured = m.get("max_formation_rms_error_m") is not None and m.get("max_setpoints_lost_fraction") is not None
    ok = r.exit_reason.value == "landed" and m["all_idle"] and m["failsafe_events"] == 0 and measured
    return Row("Section 2.4.1: the UDP links tolerate 10 % packet loss (directed formation (2.59), take-off to "
               "SafeLand, every vehicle a separate process)",
               "the UDP nodes tolerate up to 10 % packet loss",
               f"{m['n_vehicles']} vehicles, 10 % Bernoulli loss on every link: all IDLE = {m['all_idle']}, "
               f"{m['failsafe_events']} failsafe events, followers' rms formation error up to "
               f"{_num(m['max_formation_rms_error_m'], '.3f')} m, up to "
               f"{_num(m['max_setpoints_lost_fraction'], '.1f', 100.0)} % of set points lost ({r.exit_reason.value})",
               "MAVLink 2 over loopback UDP through a seeded lossy relay; the vehicles' own counters of received set "
               "points", verdict(ok), equation="section 2.4.1", scenario=SCENARIO)


ROWS: dict[str, Callable[[], Row]] = {"flight-loss-10": row_loss}
