"""The verdict vocabulary and the ``Row`` of ``uavgames reproduce`` (one place for every chapter).

A verdict comes from a computation, never from the seed's wording:

* ``holds``   -- our computation and an independent check agree with the seed's claim;
* ``fails``   -- the claim is false (a counterexample, an infeasible LMI, an unstable root);
* ``differs`` -- the claim is true in kind but a printed number or a stated
  range is not what we compute (e.g. a gain off in the last printed digit).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

__all__ = ["Verdict", "Row", "HOLDS", "FAILS", "DIFFERS", "verdict"]


class Verdict(str, Enum):
    """Outcome of checking one seed claim."""

    HOLDS = "holds"
    FAILS = "fails"
    DIFFERS = "differs"

    def __str__(self) -> str:  # "holds", not "Verdict.HOLDS", in tables and f-strings
        return self.value


HOLDS, FAILS, DIFFERS = Verdict.HOLDS, Verdict.FAILS, Verdict.DIFFERS


def verdict(ok: bool, otherwise: Verdict = FAILS) -> Verdict:
    """``HOLDS`` when ``ok``, else ``otherwise`` (``FAILS`` by default)."""
    return HOLDS if ok else Verdict(otherwise)


@dataclass(frozen=True)
class Row:
    """One line of ``uavgames reproduce``.

    Attributes
    ----------
    experiment : str
        The claim checked, with where it is in the seed.
    seed : str
        What the seed says.
    ours : str
        What we computed.
    check : str
        The independent check (a second solver, a simulation, a closed form).
    verdict : Verdict
    equation : str
        Seed equation(s), figure or section the claim comes from, e.g. ``"(2.33)"``.
    scenario : str or None
        Built-in scenario whose run backs the row (its figures go into the report).
    """

    experiment: str
    seed: str
    ours: str
    check: str
    verdict: Verdict
    equation: str = ""
    scenario: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "verdict", Verdict(self.verdict))

    def to_dict(self) -> dict:
        """The claim as printed by ``reproduce --json`` (``equation`` and ``scenario`` feed the HTML report)."""
        return {"experiment": self.experiment, "seed": self.seed, "ours": self.ours, "check": self.check,
                "verdict": self.verdict.value}
