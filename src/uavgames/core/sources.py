"""YAML sources: a file path or a built-in name -> a mapping, ``--set`` overrides,
validation with one-line messages.  Scenario files and plant files both load here.

Every problem raises :class:`~uavgames.errors.ScenarioError` naming the source
and the field, e.g. ``scenario 'x.yaml': field 'sim.dt': Input should be greater than 0``.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any, Callable, Iterable, TypeVar

import yaml
from pydantic import BaseModel, ValidationError

from uavgames.errors import ScenarioError

__all__ = ["read_source", "apply_overrides", "parse_override", "set_dotted", "format_validation", "validate_model"]

M = TypeVar("M", bound=BaseModel)


def read_source(source: str | Path, builtin_dir: Path, what: str = "scenario",
                builtins: Callable[[], Iterable[str]] | None = None) -> tuple[dict, str]:
    """Read a YAML mapping from a file, or from ``builtin_dir/<source>.yaml`` when no such file exists.

    Returns ``(mapping, where)`` with ``where`` the path that was read.
    """
    path = Path(source)
    if not path.exists():
        cand = builtin_dir / f"{source}.yaml"
        if not cand.exists():
            names = sorted(builtins()) if builtins is not None else sorted(p.stem for p in builtin_dir.glob("*.yaml"))
            raise ScenarioError(f"{what} {str(source)!r} is neither a file nor a built-in name; built-in: "
                                f"{', '.join(names)}")
        path = cand
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{what} '{path}': cannot be read as a UTF-8 text file ({exc}); "
                            "give the path of a YAML file") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{what} '{path}': not valid YAML: {exc}") from None
    if not isinstance(data, dict):
        raise ScenarioError(f"{what} '{path}': the top level must be a mapping of fields, got {type(data).__name__}")
    return data, str(path)


def parse_override(text: str) -> tuple[str, Any]:
    """Split ``dotted.key=value`` and parse the value as YAML."""
    if "=" not in text:
        raise ScenarioError(f"override {text!r} has no '='; write it as dotted.key=value, e.g. sim.t_final=20")
    key, raw = text.split("=", 1)
    try:
        value = yaml.safe_load(raw) if raw.strip() else None
    except yaml.YAMLError as exc:
        raise ScenarioError(f"override {text!r}: value is not valid YAML ({exc})") from None
    return key.strip(), value


def set_dotted(data: dict, key: str, value: Any, source: str, what: str = "scenario") -> None:
    """Set ``data[a][b][c] = value`` for ``key = "a.b.c"``, creating mappings on the way."""
    parts = key.split(".")
    if not all(parts):
        raise ScenarioError(f"{what} {source}: override key {key!r} is malformed; use dotted.key=value")
    node = data
    for p in parts[:-1]:
        child = node.get(p)
        if child is None:
            child = node[p] = {}
        if not isinstance(child, dict):
            raise ScenarioError(f"{what} {source}: cannot set {key!r}: '{p}' is not a mapping")
        node = child
    node[parts[-1]] = value


def apply_overrides(data: dict, overrides: Iterable[str] | None, source: str, what: str = "scenario") -> dict:
    """A deep copy of ``data`` with every ``dotted.key=value`` override applied (the input is not modified)."""
    data = copy.deepcopy(data)
    for item in overrides or []:
        key, value = parse_override(item)
        set_dotted(data, key, value, source, what)
    return data


def format_validation(err: ValidationError, source: str, what: str = "scenario",
                      schema_doc: str = "docs/architecture.md") -> str:
    """One-line message naming every invalid field of a pydantic error."""
    lines = []
    for e in err.errors():
        loc = ".".join(str(p) for p in e["loc"]) or "(top level)"
        msg = e["msg"]
        if e["type"] == "missing":
            msg = "this field is required"
        elif e["type"] == "extra_forbidden":
            msg = f"unknown field (check the spelling; see {schema_doc} for the schema)"
        elif e["type"] == "finite_number":
            msg = "must be a finite number (NaN and inf are not allowed)"
        lines.append(f"field '{loc}': {msg} (got {e.get('input')!r})")
    return f"{what} {source}: " + "; ".join(lines)


def validate_model(model: type[M], data: dict, source: str, what: str = "scenario",
                   schema_doc: str = "docs/architecture.md") -> M:
    """``model.model_validate(data)`` with a :class:`ScenarioError` naming each invalid field."""
    try:
        return model.model_validate(data)
    except ValidationError as err:
        raise ScenarioError(format_validation(err, repr(source), what=what, schema_doc=schema_doc)) from None
