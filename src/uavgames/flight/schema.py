"""Schema of kind ``flight``: a formation scenario flown by the software-in-the-loop stack.

```yaml
kind: flight
formation: formation-directed        # a formation scenario (built-in name or file)
set: ["sim.t_final=20"]              # overrides of that scenario
flight: {loss: 0.1, jitter_ms: 0, time_scale: 1.5, mocap_noise: 0, seed: 0,
         gcs: null, connect: [], mocap_port: 0}
```
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal, Optional

from pydantic import model_validator

from uavgames.core.schema import FiniteFloat, Model, NonNegFloat, NonNegInt, PosFloat, ScenarioHeader
from uavgames.errors import ScenarioError

__all__ = ["FlightSettings", "FlightScenario"]


class FlightSettings(Model):
    """The options of ``uavgames fly`` (see :class:`uavgames.flight.master.FlyOptions`)."""

    loss: FiniteFloat = 0.0
    jitter_ms: NonNegFloat = 0.0
    time_scale: PosFloat = 1.0
    mocap_noise: NonNegFloat = 0.0
    seed: NonNegInt = 0
    gcs: Optional[str] = None
    connect: list[str] = []
    mocap_port: NonNegInt = 0


class FlightScenario(ScenarioHeader):
    """A flight of a formation scenario on virtual (or connected) vehicles."""

    kind: Literal["flight"]
    formation: str
    set: list[str] = []
    flight: FlightSettings = FlightSettings()

    @model_validator(mode="after")
    def _resolve(self) -> "FlightScenario":
        scn = self.formation_scenario()  # the formation scenario and its overrides are valid
        self.options(Path("."))  # and so are the options (FlyOptions checks them)
        if scn.kind != "formation":
            raise ValueError(f"formation: {self.formation!r} is a scenario of kind {scn.kind!r}; name a formation")
        return self

    def formation_scenario(self):
        from uavgames.core.registry import load_scenario

        try:
            return load_scenario(self.formation, list(self.set))
        except ScenarioError as err:
            raise ValueError(f"formation: {err}") from None

    def options(self, out_dir: Path):
        from uavgames.flight.cli import parse_address
        from uavgames.flight.master import FlyOptions

        f = self.flight
        return FlyOptions(loss=f.loss, jitter_ms=f.jitter_ms, time_scale=f.time_scale, mocap_noise=f.mocap_noise,
                          seed=f.seed, gcs=None if f.gcs is None else parse_address(f.gcs, "flight.gcs"),
                          connect=tuple(parse_address(a, "flight.connect") for a in f.connect),
                          mocap_port=f.mocap_port, out_dir=out_dir)


SCHEMA = FlightScenario  #: the scenario model of kind ``flight`` (read by ``core.registry.kind_schema``)
