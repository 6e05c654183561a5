"""YAML sources: a file path or a built-in name -> a mapping, ``--set`` overrides,
validation with one-line messages.  Scenario files and plant files both load here.

Every problem raises :class:`~uavgames.errors.ScenarioError` naming the source
and the field, e.g. ``scenario 'x.yaml': field 'sim.dt': Input should be greater than 0``.
"""

from __future__ import annotations

import copy
import re
import reprlib
from pathlib import Path
from typing import Any, Callable, Iterable, TypeVar

import yaml
from pydantic import BaseModel, ValidationError

from uavgames.errors import ScenarioError

__all__ = ["read_source", "load_yaml", "excerpt", "clip", "MAX_SOURCE_BYTES", "MAX_ALIASES", "apply_overrides", "parse_override", "set_dotted", "format_validation", "validate_model"]

M = TypeVar("M", bound=BaseModel)


#: largest scenario / plant file read [bytes]: far above any real one, far below a mistaken data file
MAX_SOURCE_BYTES = 1_000_000
#: most YAML aliases (``*name``) a file may use: bounds "billion laughs" expansion
MAX_ALIASES = 100
#: longest excerpt of an offending value quoted in a message [characters]
EXCERPT_CHARS = 80


#: most nodes a YAML document may expand to (aliases counted at every use)
MAX_EXPANDED_NODES = 1_000_000



def _short_repr() -> reprlib.Repr:
    r = reprlib.Repr()  # Python 3.11 takes no keyword arguments here
    r.maxstring = r.maxother = EXCERPT_CHARS
    r.maxlist = r.maxtuple = r.maxdict = 6
    r.maxlevel = 3
    return r


_SHORT = _short_repr()


def clip(text: str, limit: int = EXCERPT_CHARS) -> str:
    """``text`` cut to at most ``limit`` characters."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


def one_line(text: Any) -> str:
    """``str(text)`` with every run of whitespace (newlines included) made one space."""
    return " ".join(str(text).split())


def excerpt(value: Any, limit: int = EXCERPT_CHARS) -> str:
    """A short ``repr`` of ``value``, at most ``limit`` characters (messages never repeat a whole input)."""
    return clip(_SHORT.repr(value), limit)


class _StrictLoader(yaml.SafeLoader):
    """YAML 1.1 safe loader that rejects duplicate keys and bounds alias use."""

    def __init__(self, stream) -> None:
        super().__init__(stream)
        self._aliases = 0

    def compose_node(self, parent, index):  # count aliases as they are composed (before any expansion)
        if self.check_event(yaml.events.AliasEvent):
            self._aliases += 1
            if self._aliases > MAX_ALIASES:
                event = self.peek_event()
                raise yaml.constructor.ConstructorError(
                    None, None, f"more than {MAX_ALIASES} aliases (*name); write the values out", event.start_mark)
        return super().compose_node(parent, index)

    def construct_mapping(self, node, deep=False):
        seen: dict = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    "while reading a mapping", node.start_mark,
                    f"duplicate key {excerpt(key)} (first at line {seen[key] + 1}); a key may appear once",
                    key_node.start_mark)
            seen[key] = key_node.start_mark.line
        return super().construct_mapping(node, deep=deep)


#: YAML 1.2 floats: PyYAML (YAML 1.1) reads ``8e-6`` (no dot) as a *string*; with strict number
#: fields that would reject the way everybody writes small constants, so the loader reads them as floats.
_FLOAT_1_2 = re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
    |[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""", re.X)
_StrictLoader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_1_2, list("-+0123456789."))


def _expanded_size(node, memo: dict) -> int:
    """Nodes of the document with every alias expanded (shared nodes computed once)."""
    key = id(node)
    if key in memo:
        if memo[key] is None:
            raise yaml.YAMLError(f"an alias refers to a value that contains it (line {node.start_mark.line + 1}); "
                                 "a scenario cannot be recursive")
        return memo[key]
    memo[key] = None  # in progress: meeting it again below is a cycle
    size = 1
    if isinstance(node, yaml.SequenceNode):
        size += sum(_expanded_size(c, memo) for c in node.value)
    elif isinstance(node, yaml.MappingNode):
        size += sum(_expanded_size(k, memo) + _expanded_size(v, memo) for k, v in node.value)
    memo[key] = size
    return size


def _parse(text: str) -> Any:
    loader = _StrictLoader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        size = _expanded_size(node, {})
        if size > MAX_EXPANDED_NODES:
            raise yaml.YAMLError(f"the document expands to {size} values (aliases repeated), more than "
                                 f"{MAX_EXPANDED_NODES}; write the values out")
        return loader.construct_document(node)
    finally:
        loader.dispose()


def load_yaml(text: str, where: str, what: str = "scenario") -> Any:
    """Parse YAML text: safe types only, no duplicate keys, bounded aliases; a problem is a :class:`ScenarioError`."""
    try:
        return _parse(text)
    except yaml.YAMLError as exc:
        raise ScenarioError(f"{what} '{where}': not valid YAML: {clip(one_line(exc), 400)}") from None
    except RecursionError:
        raise ScenarioError(f"{what} '{where}': nested too deeply to read; flatten the file") from None


def _resolve(source: str | Path, builtin_dir: Path, what: str, builtins) -> Path:
    text = str(source)
    if "\x00" in text:
        raise ScenarioError(f"{what} {excerpt(text)}: the name contains a NUL byte; give a file path or a built-in name")
    path = Path(text)
    if path.exists():
        return path
    cand = builtin_dir / f"{text}.yaml"
    if "/" not in text and cand.exists():
        return cand
    names = sorted(builtins()) if builtins is not None else sorted(p.stem for p in builtin_dir.glob("*.yaml"))
    raise ScenarioError(f"{what} {excerpt(text)} is neither a file nor a built-in name; built-in: {', '.join(names)}")


def read_source(source: str | Path, builtin_dir: Path, what: str = "scenario",
                builtins: Callable[[], Iterable[str]] | None = None) -> tuple[dict, str]:
    """Read a YAML mapping from a file, or from ``builtin_dir/<source>.yaml`` when no such file exists.

    The file must be a regular, readable UTF-8 text file of at most :data:`MAX_SOURCE_BYTES`, with
    no duplicate keys and at most :data:`MAX_ALIASES` aliases.  Returns ``(mapping, where)`` with
    ``where`` the path that was read.
    """
    path = _resolve(source, builtin_dir, what, builtins)
    if path.is_dir():
        raise ScenarioError(f"{what} '{path}' is a directory; give the path of a YAML file")
    try:
        size = path.stat().st_size
        if size > MAX_SOURCE_BYTES:
            raise ScenarioError(f"{what} '{path}' is {size} bytes, more than the {MAX_SOURCE_BYTES} a scenario or "
                                "plant file may have; is it the right file?")
        raw = path.read_bytes()
    except OSError as exc:
        raise ScenarioError(f"{what} '{path}' cannot be read ({exc.strerror or exc}); check the path and its "
                            "permissions") from None
    if b"\x00" in raw:
        raise ScenarioError(f"{what} '{path}' contains NUL bytes: it is not a text file; give a YAML file")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{what} '{path}' is not UTF-8 text (byte {exc.start}); save it as UTF-8") from None
    data = load_yaml(text, str(path), what)
    if not isinstance(data, dict):
        raise ScenarioError(f"{what} '{path}': the top level must be a mapping of fields, got {type(data).__name__}")
    return data, str(path)


def parse_override(text: str) -> tuple[str, Any]:
    """Split ``dotted.key=value`` and parse the value as YAML."""
    if "=" not in text:
        raise ScenarioError(f"override {excerpt(text)} has no '='; write it as dotted.key=value, e.g. sim.t_final=20")
    key, raw = text.split("=", 1)
    try:
        value = _parse(raw) if raw.strip() else None
    except (yaml.YAMLError, RecursionError) as exc:
        raise ScenarioError(f"override {excerpt(text)}: the value is not valid YAML ({clip(one_line(exc), 200)})") from None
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
        elif e["type"] in ("float_type", "int_type", "bool_type") and isinstance(e.get("input"), (bool, str)):
            msg += " (true/false and quoted strings are not numbers; write the number itself)"
        lines.append(f"field '{loc}': {msg} (got {excerpt(e.get('input'))})")
    return f"{what} {source}: " + "; ".join(lines)


def validate_model(model: type[M], data: dict, source: str, what: str = "scenario",
                   schema_doc: str = "docs/architecture.md") -> M:
    """``model.model_validate(data)`` with a :class:`ScenarioError` naming each invalid field."""
    try:
        return model.model_validate(data)
    except ValidationError as err:
        raise ScenarioError(format_validation(err, repr(source), what=what, schema_doc=schema_doc)) from None
