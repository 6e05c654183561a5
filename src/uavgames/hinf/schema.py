"""Schemas of chapter 4: kind ``hinf`` (the F-16 study, seed section 4.4) and plant files
(``uavgames hinf design PLANT``) with their learning and algorithm settings."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Literal, Optional

from pydantic import Field, model_validator

from uavgames.core.schema import Int, Matrix, Model, NonNegInt, PosFloat, PosInt, ScenarioHeader

__all__ = ["HinfScenario", "F16Study", "LearningConfig", "AlgorithmConfig", "PlantFile"]


class LearningConfig(Model):
    """Data collection and learner settings for Algorithms 3-4 (defaults are plant-independent)."""

    T: PosFloat = 0.1
    n_groups: Optional[PosInt] = None
    steps: Annotated[PosInt, Field(ge=2, multiple_of=2)] = 100
    noise: PosFloat = 1.0
    disturbance_noise: PosFloat = 1.0
    n_sines: PosInt = 8
    w_min: PosFloat = 0.1
    w_max: PosFloat = 30.0
    seed: Int = 0
    k: PosFloat = 1.0
    n_blocks: Optional[PosInt] = None
    tol: PosFloat = 1e-10
    max_iter: PosInt = 50

    def groups_for(self, n: int, m: int, p: int) -> int:
        """``n_groups`` or, when unset, twice the minimum n(n+1)/2 + np + nm (Remark 15)."""
        from uavgames.hinf.learning import min_data_groups  # (validating a scenario loads no learner)

        return int(self.n_groups) if self.n_groups is not None else 2 * min_data_groups(n, m, p)


class AlgorithmConfig(Model):
    """Settings of the model-based iterations (Algorithms 1-2)."""

    variant: Literal["seed", "newton"] = "seed"
    tol: PosFloat = 1e-12
    max_iter: PosInt = 200


class PlantFile(Model):
    """A plant file (keys: docs/chapter4.md): the matrices of (4.1)-(4.5), gamma and the design settings."""

    name: str = "plant"
    description: str = ""
    A: Matrix
    B: Matrix
    C: Matrix
    D: Matrix
    Q: Matrix
    R: Matrix
    gamma: PosFloat
    F0: Optional[Matrix] = None
    L: Optional[Matrix] = None
    X0: Optional[Matrix] = None
    algorithm: AlgorithmConfig = AlgorithmConfig()
    learning: LearningConfig = LearningConfig()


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
    seed: NonNegInt = 0

    @model_validator(mode="after")
    def _steps(self) -> "HinfScenario":
        if not self.dt <= self.t_final / 10:
            raise ValueError(f"dt = {self.dt:g} s leaves fewer than 10 samples in t_final = {self.t_final:g} s; "
                             "the response figures need dt <= t_final / 10")
        return self

    def to_domain(self) -> F16Study:
        return F16Study(t_final=self.t_final, dt=self.dt, seed=self.seed)


SCHEMA = HinfScenario  #: the scenario model of kind ``hinf`` (read by ``core.registry.kind_schema``)
