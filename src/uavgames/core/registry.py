"""The scenario-kind registry: ``kind`` -> the package that implements it.

Every kind provides the same parts in a :class:`ScenarioKind` (its module's
``KIND``): a pydantic ``schema`` with a ``to_domain()`` step, ``run``
(validated scenario -> frozen :class:`~uavgames.core.result.RunResult`),
``write`` (result -> MCAP / figures / summary files in a folder), its
``reproduce`` rows and, for verbs beyond ``run``, a Typer sub-app.

Adding a kind is one package and one line in :data:`KINDS`.
"""

from __future__ import annotations

import importlib
import importlib.util
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any, Callable, Mapping

from uavgames.core.sources import apply_overrides, read_source, validate_model
from uavgames.core.verdict import Row
from uavgames.errors import ScenarioError

__all__ = ["ScenarioKind", "KINDS", "get_kind", "all_kinds", "kind_app", "kind_schema", "load_scenario", "validate",
           "builtin_dir", "builtin_names", "run_builtin", "Progress"]

Progress = Callable[[float], None]

#: kind name -> module that defines ``KIND`` (the registry lines; order = order of ``reproduce`` rows)
KINDS: dict[str, str] = {
    "single": "uavgames.single.kind",
    "formation": "uavgames.formation.kind",
    "hinf": "uavgames.hinf.kind",
    "pursuit": "uavgames.pursuit.kind",
    "containment": "uavgames.containment.kind",
    "flight": "uavgames.flight.kind",
}

#: kind of a scenario file without a ``kind`` key
DEFAULT_KIND = "single"


@dataclass(frozen=True)
class ScenarioKind:
    """The parts of one scenario kind.

    Attributes
    ----------
    name : str
        The ``kind:`` value of its scenario files.
    schema : type
        Pydantic model of a scenario file.
    run : callable ``(scenario, progress=None, *, stop=None, log=None) -> RunResult``
        Builds the domain objects (``scenario.to_domain()``) and runs them; pure, writes nothing
        itself.  ``stop`` and ``log`` are optional keyword arguments that
        :func:`uavgames.core.runner.run_to_folder` passes when ``run`` accepts them:
        ``stop`` (a :class:`~uavgames.sim.guard.StopFlag`) is checked at the kind's checkpoints
        (the simulator: every control period) and ends the run with an ``interrupted`` exit reason;
        ``log`` (a :data:`~uavgames.sim.guard.LogFactory`) is called once with the agents' topic
        names and returns the sink the simulator streams its samples into (the MCAP log).
    write : callable ``(result, out_dir, *, with_log=True) -> list[Path]``
        Writes the result's files into ``out_dir`` (created); computes nothing.  Each file is written
        to a temporary name and renamed (``core.outputs.atomic_path``); names come from
        ``core.outputs.safe_stem``.  ``with_log=False`` (passed when ``write`` accepts it and the log
        was streamed during the run) skips the MCAP log.
    rows : Mapping[str, Callable[[], Row]]
        The kind's ``uavgames reproduce`` rows, by experiment name (in the order they print).
    app : typer.Typer or None
        The kind's sub-app (``uavgames <kind> ...``) for verbs beyond ``run``.
    analyze : callable ``(scenario, **options) -> dict`` or None
        What ``uavgames analyze SCENARIO`` prints for this kind (options: the command's kind-specific
        flags that were given, e.g. ``model`` for formations; a kind raises ``ScenarioError`` on one it
        does not take).  None: the kind has no analysis.
    run_many : callable ``(scenarios: list) -> list[RunResult]`` or None
        Validated scenarios -> their results, in order: the same as calling ``run`` on each, but allowed to
        batch them (e.g. in one compiled simulation).  ``uavgames sweep`` uses it for each task's batch of
        points when present, else ``run`` per point.  None: no batched path.
    help : str
        One line for ``uavgames --help``.
    """

    name: str
    schema: type
    run: Callable[..., Any]
    write: Callable[..., list]
    rows: Mapping[str, Callable[[], Row]]
    app: Any = None
    help: str = ""
    analyze: Callable[..., dict] | None = None
    run_many: Callable[[list], list] | None = None


def _registry_module(name: str) -> str:
    if name not in KINDS:
        raise ScenarioError(f"unknown scenario kind {name!r}; known kinds: {', '.join(KINDS)}")
    return KINDS[name]


def get_kind(name: str) -> ScenarioKind:
    """The registered kind ``name`` (imports its package on first use)."""
    kind = importlib.import_module(_registry_module(name)).KIND
    if kind.name != name:
        raise RuntimeError(f"registry line {name!r} points at a package whose KIND is {kind.name!r}")
    return kind


def all_kinds() -> list[ScenarioKind]:
    return [get_kind(n) for n in KINDS]


def kind_schema(name: str) -> type:
    """The scenario model of kind ``name``.  When the kind's registry module sits in a package whose module
    ``schema`` sets ``SCHEMA`` (every built-in kind), that module alone is imported: validating a scenario
    needs no runner, rows or figures.  Otherwise (e.g. a kind in a single module) it is ``KIND.schema``.
    Either way it is the kind's own ``KIND.schema`` (tests/test_registry_apps.py)."""
    module = _registry_module(name)
    package = module.rpartition(".")[0]
    if package and importlib.util.find_spec(package + ".schema") is not None:
        schema = getattr(importlib.import_module(package + ".schema"), "SCHEMA", None)
        if schema is not None:
            return schema
    return get_kind(name).schema


def kind_app(name: str):
    """The typer sub-app of kind ``name`` (``uavgames <name> ...``), or None: the ``app`` of the module ``cli``
    beside the kind's registry module, imported without the rest of the kind (so the command line starts
    without every kind's numerics).  The kind's ``KIND.app`` is the same object (tests/test_registry_apps.py)."""
    module = _registry_module(name).rsplit(".", 1)[0] + ".cli"
    if importlib.util.find_spec(module) is None:
        return None
    return getattr(importlib.import_module(module), "app", None)


def builtin_dir() -> Path:
    """Folder of the built-in scenario files."""
    return Path(str(resources.files("uavgames") / "scenarios"))


def builtin_names() -> list[str]:
    return sorted(p.stem for p in builtin_dir().glob("*.yaml"))


def validate(data: dict, source: str = "<dict>", overrides: list[str] | None = None):
    """Apply dotted overrides, pick the schema by ``kind`` and validate (the input is not modified)."""
    data = apply_overrides(data, overrides, source)
    name = data.get("kind", DEFAULT_KIND)
    if not isinstance(name, str) or name not in KINDS:
        raise ScenarioError(f"scenario {source!r}: field 'kind': unknown kind {name!r}; choose one of "
                            f"{', '.join(KINDS)}")
    return validate_model(kind_schema(name), data, source)


def load_scenario(source: str | Path, overrides: list[str] | None = None):
    """Load and validate a scenario file or built-in name, with ``--set`` overrides."""
    data, where = read_source(source, builtin_dir(), "scenario", builtin_names)
    return validate(data, where, overrides)


def run(scenario, progress: Progress | None = None):
    """Run a validated scenario with its kind's ``run``."""
    return get_kind(scenario.kind).run(scenario, progress=progress)


@lru_cache(maxsize=None)
def run_builtin(name: str):
    """One run per built-in scenario per process (``reproduce`` rows share runs)."""
    return run(load_scenario(name))
