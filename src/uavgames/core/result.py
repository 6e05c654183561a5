"""The result every scenario kind's ``run`` returns, and the summary file every ``write`` ends with.

A kind's result is a frozen dataclass that derives from :class:`RunResult`:
the scenario config it ran, a reason it ended (an enum), a message, and its
metrics (a read-only mapping); kinds add their own arrays (a
:class:`~uavgames.sim.result.SimResult`, a design study, ...).  ``to_dict()``
is the one serialisable view (what ``--json`` prints and ``summary.json`` holds).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping

from pydantic import BaseModel

from uavgames.core.jsonio import write_json
from uavgames.core.outputs import inside, output_errors, safe_stem

__all__ = ["RunResult", "write_summary", "frozen_metrics"]


def frozen_metrics(metrics: Mapping[str, Any]) -> Mapping[str, Any]:
    """A read-only copy of a metrics mapping."""
    return MappingProxyType(dict(metrics))


@dataclass(frozen=True, eq=False)
class RunResult:
    """What every kind's ``run`` returns (subclass it and add the kind's own fields).

    Attributes
    ----------
    config : pydantic model
        The validated scenario that ran (its ``name`` and ``kind`` name the run).
    exit_reason : Enum
        Why the run ended (:class:`~uavgames.sim.result.ExitReason` for time simulations).
    message : str
        Detail of the exit reason.
    metrics : Mapping[str, float | list | None]
        Scalar summary values; non-finite values are written as JSON ``null``.
    """

    config: BaseModel
    exit_reason: Enum
    message: str
    metrics: Mapping[str, Any]

    def __post_init__(self) -> None:
        object.__setattr__(self, "metrics", frozen_metrics(self.metrics))

    @property
    def scenario(self) -> str:
        return self.config.name

    def to_dict(self) -> dict:
        return {"scenario": self.config.name, "kind": self.config.kind, "exit_reason": self.exit_reason.value,
                "message": self.message, "metrics": dict(self.metrics)}


def write_summary(result: RunResult, out_dir: Path) -> Path:
    """``<name>-summary.json``: the result's ``to_dict()`` plus the scenario config (strict JSON), written to a
    temporary name and renamed; a name that is not a safe file stem or a failed write is an ``OutputError``."""
    payload = {**result.to_dict(), "scenario_config": result.config.model_dump(mode="json")}
    path = inside(out_dir, f"{safe_stem(result.config.name)}-summary.json")
    with output_errors(path):
        return write_json(path, payload)
