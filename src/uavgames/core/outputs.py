"""Output file names and atomic writes: what every writer shares.

* :func:`safe_stem` -- a scenario name used in a file name must be a plain stem: no path
  separator, no NUL or control character, not ``.``/``..`` or hidden, at most
  :data:`MAX_STEM_BYTES` bytes.  Anything else is an :class:`~uavgames.errors.OutputError`
  (the scenario schema rejects such names earlier, with the field named; this is the writers'
  own guard, defence in depth).
* :func:`inside` -- ``folder / filename`` after checking that the name is a plain file name,
  so an output path never leaves its folder.
* :func:`atomic_path` -- write to ``<name>.tmp`` in the same folder and rename it over the
  final name, so a reader (or a killed run) never sees half a file; an ``OSError`` (a full
  disk, a read-only folder) becomes an :class:`~uavgames.errors.OutputError` naming the file.
"""

from __future__ import annotations

import os
import unicodedata
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from uavgames.errors import OutputError

__all__ = ["MAX_STEM_BYTES", "TMP_SUFFIX", "safe_stem", "inside", "atomic_path", "output_errors"]

#: longest stem [UTF-8 bytes]: leaves room for the longest suffix within a 255-byte file name
MAX_STEM_BYTES = 200
#: suffix of a file being written (renamed over the final name when complete)
TMP_SUFFIX = ".tmp"

_BAD_CATEGORIES = {"Cc", "Cs", "Zl", "Zp"}  # control, surrogate, line and paragraph separators


def _problem(name: object) -> str | None:
    if not isinstance(name, str) or not name:
        return "it is empty" if name == "" else "it is not a string"
    if name in (".", ".."):
        return "it names a folder"
    if name.startswith("."):
        return "it starts with '.' (a hidden file)"
    if "/" in name or "\\" in name:
        return "it contains a path separator"
    if any(unicodedata.category(c) in _BAD_CATEGORIES for c in name):
        return "it contains a NUL or control character"
    if len(name.encode("utf-8", "surrogatepass")) > MAX_STEM_BYTES:
        return f"it is longer than {MAX_STEM_BYTES} bytes"
    return None


def safe_stem(name: str) -> str:
    """``name`` if it can be used as the stem of an output file name, else :class:`OutputError`."""
    why = _problem(name)
    if why is not None:
        raise OutputError(f"name {name!r} cannot be used in an output file name: {why}; use letters, digits, "
                          "'-', '_' and '.' (not first)")
    return name


def inside(folder: str | os.PathLike, filename: str) -> Path:
    """``folder / filename``, checked to be a file directly inside ``folder`` (else :class:`OutputError`)."""
    path = Path(folder) / safe_stem(filename)
    if path.parent != Path(folder):  # cannot happen for a safe name; the guard states the promise
        raise OutputError(f"output file {filename!r} would leave the output folder {folder}")
    return path


@contextmanager
def output_errors(path: str | os.PathLike) -> Iterator[None]:
    """Turn an ``OSError`` raised while writing ``path`` into an :class:`OutputError` that names it."""
    try:
        yield
    except OutputError:
        raise
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {exc.strerror or exc}; free disk space, check the "
                          "permissions or choose another --out") from exc


@contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; when the block succeeds, rename it to ``path``.

    On failure the temporary file is removed and nothing replaces ``path``.
    """
    path = Path(path)
    tmp = path.with_name(path.name + TMP_SUFFIX)
    try:
        with output_errors(path):
            yield tmp
            os.replace(tmp, path)
    except BaseException:
        try:
            tmp.unlink(missing_ok=True)
        except OSError:
            pass
        raise
