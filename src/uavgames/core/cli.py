"""What every command shares: the one error boundary, progress bars, ``--json`` output.

Every command body runs inside :func:`error_boundary`: a named
:class:`~uavgames.errors.UavgamesError` becomes ``error: Name: message`` on
stderr (or, with ``--json``, one strict-JSON object
``{"error": Name, "message": ...}`` on stdout) and exit code 2.
"""

from __future__ import annotations

from contextlib import contextmanager
from typing import Any, Callable, Iterator

import typer
from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

from uavgames.core.jsonio import dumps
from uavgames.errors import UavgamesError

__all__ = ["error_boundary", "progress_bar", "show_progress", "emit_json", "err_console", "EXIT_ERROR"]

EXIT_ERROR = 2
err_console = Console(stderr=True)


def emit_json(payload: Any) -> None:
    """Print ``payload`` as one line of strict JSON on stdout."""
    print(dumps(payload))


@contextmanager
def error_boundary(as_json: bool) -> Iterator[None]:
    """Turn a named error into a one-line message (or JSON object) and exit code 2."""
    try:
        yield
    except UavgamesError as exc:
        if as_json:
            emit_json({"error": type(exc).__name__, "message": str(exc)})
        else:
            err_console.print(f"[bold red]error[/]: {type(exc).__name__}: {escape(str(exc))}", highlight=False)
        raise typer.Exit(code=EXIT_ERROR) from None


def show_progress(as_json: bool) -> bool:
    """Progress bars only on a terminal and never with ``--json``."""
    return not as_json and err_console.is_terminal


@contextmanager
def progress_bar(enabled: bool, label: str) -> Iterator[Callable[..., None] | None]:
    """Yield ``update(fraction, label=None)`` (or None when disabled)."""
    if not enabled:
        yield None
        return
    with Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.percentage:>3.0f}%"),
                  TimeRemainingColumn(), console=err_console, transient=True) as prog:
        task = prog.add_task(label, total=1.0)

        def update(frac: float, what: str | None = None) -> None:
            prog.update(task, completed=frac, **({"description": what} if what else {}))

        yield update
