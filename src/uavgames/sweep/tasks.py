"""What a Dask task of a sweep runs: a batch of points -> one plain result record per point.

A task gets plain data (each point's scenario mapping, not a pydantic object, so it pickles to any worker),
validates it there, and runs the batch with the kind's ``run_many`` when it has one (one batched, possibly
compiled, simulation for the whole batch), else the kind's ``run`` per point.  A named error of one point
(:class:`~uavgames.errors.UavgamesError`) becomes that point's record with ``exit_reason: "error"``; a
named error of ``run_many`` makes the batch run point by point, so the failing point is the one marked.
Any other exception is a bug: it fails the task (Dask retries it, then the sweep stops).
"""

from __future__ import annotations

import os
import time
from typing import Any

from uavgames.core.jsonio import dumps, to_jsonable
from uavgames.core.registry import get_kind, validate
from uavgames.errors import UavgamesError

__all__ = ["run_batch", "flatten_metrics", "ERROR_EXIT"]

#: ``exit_reason`` of a point whose run raised a named error (the ``error`` column says which)
ERROR_EXIT = "error"


def flatten_metrics(metrics: dict, prefix: str = "") -> dict[str, Any]:
    """Metrics as flat scalar columns: numbers and booleans -> float (non-finite -> None), strings kept,
    nested mappings flattened with dotted names, lists -> their strict JSON text."""
    out: dict[str, Any] = {}
    for k, v in metrics.items():
        name = f"{prefix}{k}"
        v = to_jsonable(v)
        if isinstance(v, dict):
            out.update(flatten_metrics(v, name + "."))
        elif v is None or isinstance(v, (bool, int, float)):
            out[name] = None if v is None else float(v)
        elif isinstance(v, str):
            out[name] = v
        else:
            out[name] = dumps(v)
    return out


def _record(key: str, result=None, error: BaseException | None = None, elapsed: float = 0.0,
            batched: bool = False) -> dict:
    if error is not None:
        return {"key": key, "exit_reason": ERROR_EXIT, "message": str(error),
                "error": f"{type(error).__name__}: {error}", "metrics": {}, "elapsed_s": elapsed, "batched": batched}
    d = result.to_dict()
    return {"key": key, "exit_reason": str(d["exit_reason"]), "message": str(d.get("message", "")), "error": None,
            "metrics": flatten_metrics(dict(d.get("metrics", {}))), "elapsed_s": elapsed, "batched": batched}


def _one(kind, key: str, scn) -> dict:
    t0 = time.perf_counter()
    try:
        result = kind.run(scn)
    except UavgamesError as exc:
        return _record(key, error=exc, elapsed=time.perf_counter() - t0)
    return _record(key, result, elapsed=time.perf_counter() - t0)


def run_batch(items: list[dict]) -> list[dict]:
    """Run a batch of points (``{"key", "data", "where"}`` each) of one kind; one record per point, in order:
    ``{"key", "exit_reason", "message", "error", "metrics" (flat), "elapsed_s", "batched", "pid"}``."""
    scenarios = [validate(it["data"], it["where"]) for it in items]
    keys = [it["key"] for it in items]
    kinds = {s.kind for s in scenarios}
    if len(kinds) != 1:
        raise ValueError(f"a sweep batch mixes scenario kinds {sorted(kinds)}")
    kind = get_kind(kinds.pop())
    records = None
    if kind.run_many is not None and len(scenarios) > 0:
        t0 = time.perf_counter()
        try:
            results = list(kind.run_many(scenarios))
        except UavgamesError:
            results = None  # run point by point: the failing point gets the error record
        if results is not None:
            if len(results) != len(scenarios):
                raise RuntimeError(f"{kind.name}.run_many returned {len(results)} results for {len(scenarios)} "
                                   "scenarios")
            each = (time.perf_counter() - t0) / len(scenarios)
            records = [_record(k, r, elapsed=each, batched=True) for k, r in zip(keys, results)]
    if records is None:
        records = [_one(kind, k, s) for k, s in zip(keys, scenarios)]
    pid = os.getpid()
    return [{**r, "pid": pid} for r in records]
