"""What every command shares: the one error boundary, progress reporting, ``--json`` output.

Every command body runs inside :func:`error_boundary`:

* a named :class:`~uavgames.errors.UavgamesError` becomes ``error: Name: message`` on one
  line of stderr (or, with ``--json``, one strict-JSON object ``{"error": Name, "message": ...}``
  on stdout) and exit code 2;
* any other exception is a bug: it is reported the same way as ``InternalError``, with the
  command line that reproduces it and the file holding the traceback (exit code 2, never a
  bare traceback);
* an interrupt (Ctrl-C) outside a simulation ends the command with ``Interrupted`` and exit
  code 130.
"""

from __future__ import annotations

import os
import shlex
import sys
import tempfile
import time
import traceback
from contextlib import contextmanager
from typing import Any, Callable, Iterator

import typer
from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

from uavgames.core.jsonio import dumps
from uavgames.core.sources import clip, one_line
from uavgames.errors import UavgamesError

__all__ = ["error_boundary", "progress_bar", "emit_json", "err_console", "EXIT_ERROR", "EXIT_INTERRUPTED",
           "TICK_SECONDS", "print_mapping"]

EXIT_ERROR = 2
EXIT_INTERRUPTED = 130
#: off a terminal, a progress line goes to stderr at most this often [s]
TICK_SECONDS = 5.0
#: longest error message printed [characters]
MAX_MESSAGE = 2000
err_console = Console(stderr=True)


def emit_json(payload: Any) -> None:
    """Print ``payload`` as one line of strict JSON on stdout."""
    print(dumps(payload), flush=True)


def _report(name: str, message: str, as_json: bool, code: int) -> None:
    message = clip(one_line(message), MAX_MESSAGE)
    if as_json:
        emit_json({"error": name, "message": message})
    else:
        err_console.print(f"[bold red]error[/]: {name}: {escape(message)}", highlight=False, soft_wrap=True)
    raise typer.Exit(code)


def _command_line() -> str:
    return " ".join(shlex.quote(a) for a in ["uavgames", *sys.argv[1:]])


def _save_traceback() -> str:
    fd, path = tempfile.mkstemp(prefix="uavgames-internal-", suffix=".txt")
    with os.fdopen(fd, "w") as f:
        f.write(f"command: {_command_line()}\n\n{traceback.format_exc()}")
    return path


@contextmanager
def error_boundary(as_json: bool) -> Iterator[None]:
    """Turn every failure into one line (or one JSON object) and an exit code; see the module doc."""
    try:
        yield
    except UavgamesError as exc:
        _report(type(exc).__name__, str(exc), as_json, EXIT_ERROR)
    except (typer.Exit, typer.Abort, SystemExit):
        raise
    except KeyboardInterrupt:
        _report("Interrupted", "interrupted by the user (SIGINT)", as_json, EXIT_INTERRUPTED)
    except Exception as exc:  # a bug: report it with what is needed to reproduce it, never a bare traceback
        where = _save_traceback()
        _report("InternalError", f"{type(exc).__name__}: {exc} -- this is a bug in uavgames, please report it "
                f"with the command `{_command_line()}` and the traceback in {where}", as_json, EXIT_ERROR)


def _ticker(label: str) -> Callable[..., None]:
    """Progress as a short stderr line at most every :data:`TICK_SECONDS` (for logs and pipes)."""
    start = last = time.monotonic()

    def update(frac: float, what: str | None = None) -> None:
        nonlocal last
        now = time.monotonic()
        if now - last >= TICK_SECONDS or (frac >= 1.0 and now - start >= TICK_SECONDS):
            last = now
            print(f"{what or label}: {100 * frac:3.0f} % after {now - start:.0f} s", file=sys.stderr, flush=True)

    return update


@contextmanager
def progress_bar(label: str, *, as_json: bool = False, quiet: bool = False) -> Iterator[Callable[..., None] | None]:
    """Yield ``update(fraction, label=None)``: a bar on a terminal, a line every few seconds off one,
    nothing with ``--json`` or ``--quiet``."""
    if as_json or quiet:
        yield None
        return
    if not err_console.is_terminal:
        yield _ticker(label)
        return
    with Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.percentage:>3.0f}%"),
                  TimeRemainingColumn(), console=err_console, transient=True) as prog:
        task = prog.add_task(label, total=1.0)

        def update(frac: float, what: str | None = None) -> None:
            prog.update(task, completed=frac, **({"description": what} if what else {}))

        yield update


def print_mapping(title: str, out: dict, skip: tuple[str, ...] = ("scenario",), width: int = 160) -> None:
    """A two-column table of ``out`` (what ``analyze`` prints without ``--json``); a value longer than
    ``width`` characters as JSON is replaced by a pointer to ``--json``."""
    import json

    from rich.console import Console
    from rich.table import Table

    from uavgames.core.jsonio import to_jsonable

    table = Table(title=title)
    table.add_column("quantity")
    table.add_column("value")
    for k, v in out.items():
        if k in skip:
            continue
        text = json.dumps(to_jsonable(v)) if isinstance(v, (dict, list, tuple)) else str(v)
        table.add_row(k, text if len(text) <= width else f"({len(text)} characters: use --json)")
    Console().print(table)

