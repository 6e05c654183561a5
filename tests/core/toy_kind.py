"""A complete scenario kind in one small module: what the recipe in docs/architecture.md asks for."""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from pathlib import Path
from typing import Literal

from uavgames.core.registry import ScenarioKind
from uavgames.core.result import RunResult, write_summary
from uavgames.core.schema import PosFloat, ScenarioHeader
from uavgames.core.verdict import Row, verdict


class ToyOutcome(str, Enum):
    DECAYED = "decayed"


class ToyScenario(ScenarioHeader):
    kind: Literal["toy"]
    rate: PosFloat = 1.0
    t_final: PosFloat = 2.0

    def to_domain(self) -> tuple[float, float]:
        return self.rate, self.t_final


@dataclass(frozen=True, eq=False)
class ToyResult(RunResult):
    final: float = 0.0


def run(scn: ToyScenario, progress=None) -> ToyResult:

    rate, t = scn.to_domain()
    x = math.exp(-rate * t)
    return ToyResult(scn, ToyOutcome.DECAYED, f"x(t) = exp(-{rate} t)", {"final_x": x}, final=x)


def write(result: ToyResult, out_dir: Path) -> list[Path]:
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    return [write_summary(result, Path(out_dir))]


def _row() -> Row:
    r = run(ToyScenario(name="toy", kind="toy"))
    return Row("toy decay", "x(2) < 1", f"x(2) = {r.final:.4f}", "closed form", verdict(r.final < 1))


KIND = ScenarioKind(name="toy", schema=ToyScenario, run=run, write=write, rows={"toy-decay": _row},
                    help="A toy kind of the registry test.")
