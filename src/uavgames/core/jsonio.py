"""One JSON serialiser for every ``--json`` output and summary file.

The output is RFC 8259 JSON: ``NaN``, ``inf`` and ``-inf`` are not JSON, so
every non-finite float becomes ``null``.  What a ``null`` means is documented
per key by the result that produces it (for example an unbounded delay
margin, or an L2 gain that is infinite because the loop is unstable).
numpy arrays and scalars, tuples, enums, paths and dataclasses with a
``to_dict()`` are converted; anything else is a ``TypeError`` (never a
silent ``str()``).
"""

from __future__ import annotations

import enum
import json
import math
from pathlib import Path, PurePath
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

__all__ = ["to_jsonable", "dumps", "write_json", "loads_strict"]


def to_jsonable(v: Any) -> Any:
    """Convert ``v`` to plain JSON values (dict/list/str/int/float/bool/None), non-finite -> None."""
    if v is None or isinstance(v, str):
        return v
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, enum.Enum):
        return to_jsonable(v.value)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        f = float(v)
        return f if math.isfinite(f) else None
    if isinstance(v, (complex, np.complexfloating)):
        return [to_jsonable(v.real), to_jsonable(v.imag)]
    if isinstance(v, np.ndarray):
        return to_jsonable(v.tolist())
    if isinstance(v, (Mapping, MappingProxyType)):
        return {str(k): to_jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [to_jsonable(x) for x in v]
    if isinstance(v, PurePath):
        return str(v)
    to_dict = getattr(v, "to_dict", None)
    if callable(to_dict):
        return to_jsonable(to_dict())
    raise TypeError(f"to_jsonable: cannot serialise {type(v).__name__}; give it a to_dict()")


def dumps(v: Any, indent: int | None = None) -> str:
    """Strict JSON text of ``v`` (``allow_nan=False`` after conversion, so it cannot emit NaN)."""
    return json.dumps(to_jsonable(v), indent=indent, allow_nan=False)


def write_json(path, v: Any) -> PurePath:
    """Write ``v`` as indented strict JSON to ``path`` (via a temporary file, then rename)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(dumps(v, indent=2) + "\n")
    tmp.replace(path)
    return path


def _reject(name: str) -> Any:
    raise ValueError(f"non-standard JSON constant {name}")


def loads_strict(text: str) -> Any:
    """Parse JSON and reject ``NaN``/``Infinity`` (what ``jq`` and browsers do)."""
    return json.loads(text, parse_constant=_reject)
