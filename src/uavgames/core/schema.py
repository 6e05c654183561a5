"""Pydantic building blocks shared by every scenario kind's schema."""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, field_validator

__all__ = ["Model", "FiniteFloat", "PosFloat", "NonNegFloat", "Probability", "Vec3", "PosVec3", "NonNegVec3",
           "ScenarioHeader", "Matrix"]

FiniteFloat = Annotated[float, Field(allow_inf_nan=False)]
PosFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegFloat = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Probability = Annotated[float, Field(ge=0, le=1, allow_inf_nan=False)]
Vec3 = tuple[FiniteFloat, FiniteFloat, FiniteFloat]
PosVec3 = tuple[PosFloat, PosFloat, PosFloat]
NonNegVec3 = tuple[NonNegFloat, NonNegFloat, NonNegFloat]
Matrix = list[list[FiniteFloat]]


class Model(BaseModel):
    """Frozen, unknown keys rejected."""

    model_config = ConfigDict(extra="forbid", frozen=True)


class ScenarioHeader(Model):
    """Fields every scenario has: ``name``, ``description``, ``seed_figure`` (and its kind's ``kind``)."""

    name: str
    description: str = ""
    seed_figure: str = ""

    @field_validator("name")
    @classmethod
    def _name(cls, v: str) -> str:
        if not v.strip():
            raise ValueError("name must not be empty")
        return v

    @property
    def title(self) -> str:
        """Figure title: the name, with the seed figure in brackets when there is one."""
        return f"{self.name} ({self.seed_figure})" if self.seed_figure else self.name
