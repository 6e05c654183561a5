"""A sweep's specification: a Cartesian grid over scenario fields and seeded Monte-Carlo samples -> points.

``--grid key=v1,v2,...`` takes a dotted scenario key (the syntax of ``--set``) and a comma-separated list
of values, each parsed as YAML like :func:`uavgames.core.sources.parse_override` (commas inside ``[...]``,
``{...}`` or quotes do not split, so ``gains.K1=[1,1,2],[2,2,3]`` is two values).  ``--samples N`` gives
every grid point ``N`` samples whose seeds come from ``numpy.random.SeedSequence(--seed).spawn(N)`` and are
written into the kind's seed field (:data:`SEED_FIELDS`); sample ``i`` has the same seed at every grid
point (common random numbers).  Every point's scenario is validated here, before any work starts.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
from dataclasses import dataclass
from typing import Any

import numpy as np

from uavgames.core.jsonio import to_jsonable
from uavgames.core.registry import builtin_dir, builtin_names, validate
from uavgames.core.sources import apply_overrides, excerpt, parse_override, read_source, set_dotted
from uavgames.errors import NoSeedFieldError, ScenarioError, SweepError

__all__ = ["SEED_FIELDS", "MAX_POINTS", "GridAxis", "Point", "SweepSpec", "split_values", "parse_grid",
           "sample_seeds", "build_spec", "row_key", "canonical"]

#: kind -> the dotted field that is "the seed" of a scenario of that kind (kinds not listed have none)
SEED_FIELDS: dict[str, str] = {
    "formation": "links.seed",
    "hinf": "seed",
    "pursuit": "game.irl.seed",
    "flight": "flight.seed",
}
#: most runs (grid points x samples) one sweep may have
MAX_POINTS = 1_000_000
_OPEN, _CLOSE = "[{(", "]})"


@dataclass(frozen=True)
class GridAxis:
    """One ``--grid`` key and its values (parsed YAML), in the order given."""

    key: str
    values: tuple

    @property
    def column_type(self) -> str:
        """Parquet type of the key's column: ``bool``, ``int64``, ``float64``, ``string`` or ``json``
        (anything else: the value as a JSON string)."""
        vals = self.values
        if all(isinstance(v, bool) for v in vals):
            return "bool"
        if any(isinstance(v, bool) for v in vals):
            return "json"
        if all(isinstance(v, int) for v in vals):
            return "int64"
        if all(isinstance(v, (int, float)) for v in vals):
            return "float64"
        if all(isinstance(v, str) for v in vals):
            return "string"
        return "json"

    @property
    def numeric(self) -> bool:
        return self.column_type in ("int64", "float64")


@dataclass(frozen=True)
class Point:
    """One run of a sweep: grid point ``index``, Monte-Carlo ``sample`` and its ``seed`` (None: the scenario's
    own), the grid values ``params`` and the full scenario mapping ``data``; ``key`` identifies its row."""

    index: int
    sample: int
    seed: int | None
    params: tuple[tuple[str, Any], ...]
    key: str
    data: dict

    def task_item(self, where: str) -> dict:
        """What a task needs to run the point (plain data: pickles to any worker)."""
        return {"key": self.key, "data": self.data, "where": where}


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep: the base scenario (after ``--set``), the grid, the samples and every point."""

    where: str
    kind: str
    name: str
    base: dict
    axes: tuple[GridAxis, ...]
    samples: int | None
    seed: int
    seed_field: str | None
    points: tuple[Point, ...]

    @property
    def spec_hash(self) -> str:
        """Hash of what defines the sweep's rows (scenario mapping, grid, samples, seed)."""
        return _hash(self.identity())[:24]

    def identity(self) -> dict:
        return {"scenario": self.base, "grid": [[a.key, list(a.values)] for a in self.axes],
                "samples": self.samples, "seed": self.seed if self.samples is not None else None}

    def to_doc(self) -> dict:
        """The ``sweep.json`` document of an output folder."""
        return {"format": "uavgames-sweep/1", "spec_hash": self.spec_hash, "scenario_name": self.name,
                "kind": self.kind, "source": self.where, "seed_field": self.seed_field, "rows": len(self.points),
                "column_types": {a.key: a.column_type for a in self.axes}, **self.identity()}


def canonical(value: Any) -> str:
    """``value`` as canonical JSON (sorted keys, no spaces): the input of every hash here."""
    return json.dumps(to_jsonable(value), sort_keys=True, separators=(",", ":"), allow_nan=False)


def _hash(value: Any) -> str:
    return hashlib.sha256(canonical(value).encode()).hexdigest()


def row_key(params: tuple[tuple[str, Any], ...], sample: int, seed: int | None) -> str:
    """Stable key of a row: a hash of its grid values, sample index and seed."""
    return _hash({"params": [list(p) for p in params], "sample": sample, "seed": seed})[:20]


def split_values(text: str) -> list[str]:
    """Split ``text`` at the commas outside brackets and quotes."""
    parts, depth, quote, cur = [], 0, "", []
    for ch in text:
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch in _OPEN:
            depth += 1
        elif ch in _CLOSE:
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append("".join(cur))
            cur = []
            continue
        cur.append(ch)
    parts.append("".join(cur))
    return parts


def _parse_axis(item: str) -> GridAxis:
    if "=" not in item:
        raise SweepError(f"--grid {excerpt(item)} has no '='; write it as dotted.key=v1,v2,..., "
                         "e.g. --grid links.delay.tau=0.5,1,2")
    key, raw = item.split("=", 1)
    key = key.strip()
    if not key or not all(key.split(".")):
        raise SweepError(f"--grid {excerpt(item)}: the key is malformed; use dotted.key=v1,v2,...")
    if not raw.strip():
        raise SweepError(f"--grid {key}: the value list is empty; give at least one value, e.g. {key}=1,2")
    values = []
    for piece in split_values(raw):
        if not piece.strip():
            raise SweepError(f"--grid {key}: an empty value in {excerpt(raw)}; remove the extra comma")
        try:
            values.append(parse_override(f"{key}={piece}")[1])
        except ScenarioError as exc:
            raise SweepError(f"--grid {key}: {exc}") from None
    seen = set()
    for v in values:
        c = canonical(v)
        if c in seen:
            raise SweepError(f"--grid {key}: the value {excerpt(v)} is listed twice; list each value once")
        seen.add(c)
    return GridAxis(key, tuple(values))


def parse_grid(items: list[str]) -> tuple[GridAxis, ...]:
    """``--grid`` options -> axes; a malformed item, an empty value list, a repeated value or key is a
    :class:`SweepError`."""
    axes = [_parse_axis(item) for item in items]
    keys = [a.key for a in axes]
    for k in keys:
        if keys.count(k) > 1:
            raise SweepError(f"--grid {k} is given {keys.count(k)} times; give each key once with all its values")
    for a in axes:
        for b in axes:
            if b.key.startswith(a.key + "."):
                raise SweepError(f"--grid {a.key} and --grid {b.key} overlap (one is inside the other); "
                                 "sweep one of them")
    return tuple(axes)


def sample_seeds(seed: int, n: int) -> list[int]:
    """``n`` seeds derived from ``seed`` with ``numpy.random.SeedSequence(seed).spawn(n)`` (32-bit, >= 0)."""
    return [int(c.generate_state(1, dtype=np.uint32)[0]) for c in np.random.SeedSequence(seed).spawn(n)]


def _field(scn, dotted: str) -> Any:
    node = scn
    for part in dotted.split("."):
        node = getattr(node, part)
    return node


def _check_options(axes, set_, samples, seed, kind: str) -> str | None:
    set_keys = {parse_override(s)[0] for s in set_ or []}
    for a in axes:
        if a.key == "kind":
            raise SweepError("--grid kind: a sweep runs one scenario kind; sweep each kind separately")
        clash = [k for k in set_keys if k == a.key or k.startswith(a.key + ".") or a.key.startswith(k + ".")]
        if clash:
            raise SweepError(f"--grid {a.key} and --set {clash[0]} set the same field; give it in one place")
    if samples is not None and samples < 1:
        raise SweepError(f"--samples must be at least 1, got {samples}")
    if seed < 0:
        raise SweepError(f"--seed must be >= 0 (numpy SeedSequence entropy), got {seed}")
    field = SEED_FIELDS.get(kind)
    if samples is not None and samples > 1 and field is None:
        with_seed = ", ".join(sorted(SEED_FIELDS))
        raise NoSeedFieldError(f"--samples {samples}: scenarios of kind '{kind}' have no seed field, so every "
                               f"sample would be the same run; use --samples 1 (or none), or a kind with a seed "
                               f"field ({with_seed})")
    if samples is not None and field is not None:
        for a in axes:
            if a.key == field:
                raise SweepError(f"--grid {a.key} is the seed field of kind '{kind}', which --samples sets; "
                                 "drop --samples or the grid key")
    return field


def build_spec(scenario: str, grid: list[str] | None = None, samples: int | None = None, seed: int = 0,
               set_: list[str] | None = None) -> SweepSpec:
    """Parse and validate a sweep: every point's scenario is validated (a failing one is a :class:`SweepError`
    naming its grid values); ``samples=None`` runs each grid point once with the scenario's own seed."""
    data, where = read_source(scenario, builtin_dir(), "scenario", builtin_names)
    base = apply_overrides(data, set_, where)
    base_scn = validate(base, where)
    axes = parse_grid(list(grid or []))
    field = _check_options(axes, set_, samples, seed, base_scn.kind)
    n_grid = int(np.prod([len(a.values) for a in axes])) if axes else 1
    n = n_grid * (samples or 1)
    if n > MAX_POINTS:
        raise SweepError(f"the sweep has {n} runs ({n_grid} grid points x {samples or 1} samples), more than "
                         f"{MAX_POINTS}; split it")
    seeds = sample_seeds(seed, samples) if samples is not None and field is not None else [None] * (samples or 1)
    points = []
    for index, combo in enumerate(itertools.product(*(a.values for a in axes))):
        params = tuple((a.key, v) for a, v in zip(axes, combo))
        for sample, s in enumerate(seeds):
            points.append(_point(base, where, params, index, sample, s, field))
    return SweepSpec(where, base_scn.kind, base_scn.name, base, axes, samples, seed, field, tuple(points))


def _point(base, where, params, index, sample, seed, field) -> Point:
    data = copy.deepcopy(base)
    label = " ".join(f"{k}={canonical(v)}" for k, v in params) or "(no grid)"
    if seed is not None:
        label += f" sample {sample} ({field}={seed})"
    try:
        for k, v in params:
            set_dotted(data, k, copy.deepcopy(v), where)
        if seed is not None:
            set_dotted(data, field, seed, where)
        scn = validate(data, where)
    except ScenarioError as exc:
        raise SweepError(f"grid point {label}: {exc}") from None
    own = seed if seed is not None else (_field(scn, field) if field is not None else None)
    return Point(index, sample, own, params, row_key(params, sample, own), data)
