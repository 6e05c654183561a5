"""Schema of kind ``hinf``: the F-16 H-infinity static output-feedback study (seed section 4.4)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Literal

from pydantic import Field

from uavgames.core.schema import PosFloat, ScenarioHeader

__all__ = ["HinfScenario", "F16Study"]


@dataclass(frozen=True)
class F16Study:
    """Settings of :func:`uavgames.hinf.f16_run.f16_run`: response horizon and step [s], learning seed."""

    t_final: float
    dt: float
    seed: int


class HinfScenario(ScenarioHeader):
    """The F-16 H-infinity static output-feedback study (seed chapter 4, Figs 20-25)."""

    kind: Literal["hinf"]
    t_final: PosFloat = 10.0
    dt: PosFloat = 0.01
    seed: Annotated[int, Field(ge=0)] = 0

    def to_domain(self) -> F16Study:
        return F16Study(t_final=self.t_final, dt=self.dt, seed=self.seed)
