"""Pydantic building blocks shared by every scenario kind's schema."""

from __future__ import annotations

import re
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, Strict, field_validator

__all__ = ["Model", "FiniteFloat", "PosFloat", "NonNegFloat", "Probability", "Vec3", "PosVec3", "NonNegVec3",
           "ScenarioHeader", "Matrix", "Int", "NonNegInt", "PosInt", "Bool", "no_effect", "SAFE_NAME"]

# Strict: a bool or a quoted string is not a number (YAML `mass: true` or `mass: "1"` is an error);
# an integer is a float.
FiniteFloat = Annotated[float, Strict(), Field(allow_inf_nan=False)]
PosFloat = Annotated[float, Strict(), Field(gt=0, allow_inf_nan=False)]
NonNegFloat = Annotated[float, Strict(), Field(ge=0, allow_inf_nan=False)]
Probability = Annotated[float, Strict(), Field(ge=0, le=1, allow_inf_nan=False)]
Int = Annotated[int, Strict()]
NonNegInt = Annotated[int, Strict(), Field(ge=0)]
PosInt = Annotated[int, Strict(), Field(ge=1)]
Bool = Annotated[bool, Strict()]

#: a scenario name is used as a file stem: letters, digits, '.', '_', '-', not starting with '.'
SAFE_NAME = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9._-]{0,99}")


def no_effect(model: BaseModel, fields: tuple[str, ...], where: str, why: str) -> None:
    """Raise when any of ``fields`` was set explicitly although it has no effect (``why`` says
    what would use it)."""
    given = sorted(f for f in fields if f in model.model_fields_set)
    if given:
        raise ValueError(f"{', '.join(where + f for f in given)} {'has' if len(given) == 1 else 'have'} no effect "
                         f"{why}; remove {'it' if len(given) == 1 else 'them'}")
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
        if not SAFE_NAME.fullmatch(v):
            raise ValueError("name is used as the output file stem: use 1-100 letters, digits, '.', '_' or '-', "
                             "not starting with '.' (no spaces, slashes or control characters)")
        return v

    @property
    def title(self) -> str:
        """Figure title: the name, with the seed figure in brackets when there is one."""
        return f"{self.name} ({self.seed_figure})" if self.seed_figure else self.name
