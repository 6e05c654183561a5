"""Fake scenario kinds of the sweep tests: ``fake`` (``run`` only) and ``fakebatch`` (with ``run_many``).

Workers of a Dask cluster import this module as ``sweep.fakekind`` (``tests`` is on ``sys.path``, and spawned
worker processes inherit it); :class:`RegisterFakeKinds` adds both kinds to each worker's registry, also on a
worker that the nanny restarts after a kill.
"""

from __future__ import annotations

import dataclasses
import os
import time
from dataclasses import dataclass
from enum import Enum
from typing import Literal

import numpy as np
from distributed.diagnostics.plugin import WorkerPlugin

from uavgames.core.registry import ScenarioKind
from uavgames.core.result import RunResult
from uavgames.core.schema import Bool, FiniteFloat, Int, NonNegFloat, NonNegInt, ScenarioHeader
from uavgames.errors import ParameterError

#: registry lines of the fake kinds
FAKE_KINDS = {"fake": "sweep.fakekind", "fakebatch": "sweep.fakebatch"}
#: the seed field of both fake kinds
SEED_FIELD = "seed"


class FakeExit(str, Enum):
    DONE = "done"


class FakeScenario(ScenarioHeader):
    kind: Literal["fake"]
    x: FiniteFloat = 0.0
    n: Int = 0
    label: str = "a"
    delay_s: NonNegFloat = 0.0
    seed: NonNegInt = 0
    fail: Bool = False
    crash: Bool = False


@dataclass(frozen=True, eq=False)
class FakeResult(RunResult):
    pass


def run(scn, progress=None) -> FakeResult:
    time.sleep(scn.delay_s)
    if scn.crash:
        os._exit(3)  # the worker process dies
    if scn.fail:
        raise ParameterError(f"fake failure at x = {scn.x}")
    noise = float(np.random.default_rng(scn.seed).normal())
    return FakeResult(scn, FakeExit.DONE, "ok", {"y": scn.x ** 2 + scn.n, "noise": noise, "vec": [1.0, 2.0],
                                                  "nested": {"a": 1}, "flag": True, "count": 3, "word": "w",
                                                  "inf": float("inf"), "pid": os.getpid()})


def run_many(scenarios: list) -> list:
    """A batched run: the same results as ``run`` on each, plus the batch size as a metric."""
    if any(s.fail for s in scenarios):
        raise ParameterError("one scenario of the batch fails")
    out = []
    for s in scenarios:
        r = run(s)
        out.append(FakeResult(s, r.exit_reason, "batched", {**r.metrics, "batch_n": len(scenarios)}))
    return out


def _write(result, out_dir, **_):
    return []


KIND = ScenarioKind(name="fake", schema=FakeScenario, run=run, write=_write, rows={}, help="fake kind")


class FakeBatchScenario(FakeScenario):
    kind: Literal["fakebatch"]


BATCH_KIND = dataclasses.replace(KIND, name="fakebatch", schema=FakeBatchScenario, run_many=run_many)


class RegisterFakeKinds(WorkerPlugin):
    """Adds the fake kinds to the registry of every worker (run again on a restarted worker)."""

    name = "uavgames-fake-kinds"

    def setup(self, worker) -> None:
        from uavgames.core import registry

        registry.KINDS.update(FAKE_KINDS)


def fake_source(tmp_path, kind: str = "fake", **fields) -> str:
    """A scenario file of a fake kind."""
    lines = [f"name: {kind}-test", f"kind: {kind}", *(f"{k}: {v}" for k, v in fields.items())]
    path = tmp_path / f"{kind}.yaml"
    path.write_text("\n".join(lines) + "\n")
    return str(path)
