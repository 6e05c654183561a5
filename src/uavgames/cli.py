"""The ``uavgames`` command.

``uavgames run SCENARIO [--out DIR] [--set key=value ...] [--json]``,
``uavgames scenarios`` and ``uavgames reproduce [--only NAME] [--json]``.

With ``--json`` exactly one JSON object is printed on stdout (also on error:
``{"error": ..., "message": ...}`` with exit code 2) and no progress bar.
"""

from __future__ import annotations

import json
import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator, Optional

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

from uavgames.errors import UavgamesError

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Multi-UAV distributed control and differential games (seed reproduction and design).")
err_console = Console(stderr=True)

from uavgames.hinf.cli import app as _hinf_app  # noqa: E402  (sub-command group `uavgames hinf`)

app.add_typer(_hinf_app, name="hinf", help="H-infinity static output-feedback design (seed chapter 4).")


def _fail(exc: Exception, as_json: bool) -> None:
    if as_json:
        print(json.dumps({"error": type(exc).__name__, "message": str(exc)}))
    else:
        err_console.print(f"[bold red]error[/]: {type(exc).__name__}: {exc}")
    raise typer.Exit(code=2)


@contextmanager
def _progress(enabled: bool, label: str) -> Iterator:
    if not enabled:
        yield None
        return
    with Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.percentage:>3.0f}%"),
                  TimeRemainingColumn(), console=err_console, transient=True) as prog:
        task = prog.add_task(label, total=1.0)
        yield lambda frac: prog.update(task, completed=frac)


def _show_progress(as_json: bool) -> bool:
    return not as_json and err_console.is_terminal


@app.command()
def run(
    scenario: str = typer.Argument(..., help="Scenario file (YAML) or built-in name (see `uavgames scenarios`)."),
    out: Optional[Path] = typer.Option(None, "--out", help="Output folder (default: ./out/<scenario name>)."),
    set_: list[str] = typer.Option([], "--set", help="Override a field: dotted.key=value (value parsed as YAML)."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object (scenario, exit_reason, metrics, outputs)."),
) -> None:
    """Simulate a scenario and write its MCAP log, figures and summary."""
    from uavgames.io.scenario import load_scenario
    from uavgames.pipeline import run_scenario

    try:
        scn = load_scenario(scenario, set_)
        out_dir = out if out is not None else Path("out") / scn.name
        with _progress(_show_progress(as_json), scn.name) as cb:
            run_out = run_scenario(scn, out_dir, progress=cb)
    except UavgamesError as exc:
        _fail(exc, as_json)
        return
    summary = run_out.summary()
    if as_json:
        print(json.dumps(summary))
        return
    table = Table(title=f"{scn.name}: {summary['exit_reason']}")
    table.add_column("metric")
    table.add_column("value", justify="right")
    for k, v in summary["metrics"].items():
        table.add_row(k, ", ".join(f"{x:.6g}" for x in v) if isinstance(v, list) else f"{v:.6g}")
    Console().print(table)
    Console().print(summary["message"])
    for p in summary["outputs"]:
        Console().print(f"  wrote {p}")


@app.command()
def analyze(
    scenario: str = typer.Argument(..., help="Formation scenario file or built-in name."),
    model: Optional[str] = typer.Option(None, "--model", help="seed (2.48)/(2.52) or physical (per-link); "
                                        "default: seed if the scenario enables seed_form, else physical."),
    set_: list[str] = typer.Option([], "--set", help="Override a field: dotted.key=value."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object."),
) -> None:
    """Delay-stability certificates of a formation: Theorems 2-4, exact roots, delay margin."""
    from uavgames.analyze import analyze_formation
    from uavgames.io.scenario import load_scenario

    try:
        out = analyze_formation(load_scenario(scenario, set_), model)
    except UavgamesError as exc:
        _fail(exc, as_json)
        return
    if as_json:
        print(json.dumps(out))
        return
    table = Table(title=f"{out['scenario']}: {out['model']}")
    table.add_column("quantity")
    table.add_column("value")
    for k, v in out.items():
        if k not in ("scenario", "model"):
            table.add_row(k, json.dumps(v) if isinstance(v, (dict, list)) else str(v))
    Console().print(table)


@app.command()
def scenarios() -> None:
    """List the built-in scenarios."""
    from uavgames.io.scenario import builtin_names, load_scenario

    for name in builtin_names():
        print(f"{name:28s} {load_scenario(name).description}")


@app.command()
def reproduce(
    only: list[str] = typer.Option([], "--only", help="Run only this experiment (repeatable)."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object with the rows."),
) -> None:
    """Run the seed experiments implemented so far and print seed vs ours with verdicts."""
    from uavgames.reproduce import EXPERIMENTS, run_rows

    try:
        if any(n not in EXPERIMENTS for n in only):
            raise UavgamesError(f"unknown experiment(s) {[n for n in only if n not in EXPERIMENTS]}; "
                                f"choose from {list(EXPERIMENTS)}")
        with _progress(_show_progress(as_json), "reproduce") as cb:
            rows = run_rows(only or None, progress=None if cb is None else cb)
    except UavgamesError as exc:
        _fail(exc, as_json)
        return
    if as_json:
        print(json.dumps({"rows": [r.as_dict() for r in rows]}))
        return
    table = Table(title="uavgames reproduce", show_lines=True)
    for col in ("experiment", "seed", "ours", "independent check", "verdict"):
        table.add_column(col)
    for r in rows:
        color = "green" if r.verdict == "holds" else "red"
        table.add_row(r.experiment, r.seed, r.ours, r.check, f"[{color}]{r.verdict}[/]")
    Console(width=max(160, Console().width)).print(table)


def main() -> None:  # console-script entry point
    app()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
