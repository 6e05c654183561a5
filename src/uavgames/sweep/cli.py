"""``uavgames sweep``: a grid and/or seeded Monte-Carlo samples of a scenario, run on Dask, into a Parquet table.

Mounted by ``uavgames.cli`` as ``app.command("sweep")(sweep)``.  See docs/sweeps.md.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Optional

import typer
from rich.console import Console

from uavgames.core.cli import emit_json, error_boundary, progress_bar
from uavgames.errors import SweepError
from uavgames.sweep.spec import SweepSpec, build_spec

if TYPE_CHECKING:
    from uavgames.sweep.run import SweepOutcome

__all__ = ["sweep", "DEFAULT_WORKERS", "summary"]

#: worker processes of the embedded LocalCluster
DEFAULT_WORKERS = 2


def summary(spec: SweepSpec, outcome: "SweepOutcome", figures: list) -> dict:
    """The ``--json`` object of a sweep."""
    return {
        "scenario": spec.name,
        "kind": spec.kind,
        "spec_hash": spec.spec_hash,
        "out": str(outcome.folder),
        "table": str(outcome.table_path),
        "rows": {"total": outcome.total, "skipped": outcome.skipped, "ran": outcome.ran,
                 "errors": outcome.error_rows, "in_table": len(outcome.table)},
        "grid": {a.key: list(a.values) for a in spec.axes},
        "samples": spec.samples,
        "seed": spec.seed,
        "seed_field": spec.seed_field,
        "tasks": outcome.tasks,
        "batch_size": outcome.batch_size,
        "threads": outcome.threads,
        "scheduler": outcome.scheduler,
        "resumed": outcome.resumed,
        "timing": outcome.timings,
        "figures": [str(f.path) for f in figures],
        "delay_margins_s": {f.key: list(f.margins) for f in figures if f.margins or f.note},
    }


def sweep(
    scenario: str = typer.Argument(..., help="Scenario file (YAML) or built-in name."),
    grid: list[str] = typer.Option([], "--grid", help="A grid axis: dotted.key=v1,v2,... (values parsed as YAML; "
                                   "repeat for a Cartesian product)."),
    samples: Optional[int] = typer.Option(None, "--samples", help="Monte-Carlo samples per grid point, each with "
                                          "its own seed in the kind's seed field (e.g. formation links.seed)."),
    seed: int = typer.Option(0, "--seed", help="Entropy of numpy SeedSequence that derives the samples' seeds."),
    set_: list[str] = typer.Option([], "--set", help="Override a field of every run: dotted.key=value."),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="Address of a running Dask scheduler "
                                            "(tcp://host:port); default: an embedded LocalCluster."),
    workers: Optional[int] = typer.Option(None, "--workers", help=f"Worker processes of the embedded cluster "
                                          f"(default {DEFAULT_WORKERS}; one thread each)."),
    batch_size: Optional[int] = typer.Option(None, "--batch-size", help="Runs per task (default: about 4 tasks "
                                             "per worker thread, at most 64 runs each)."),
    metric: list[str] = typer.Option([], "--metric", help="Metric to plot against each numeric grid key "
                                     "(repeatable; default: the kind's usual ones)."),
    figures: bool = typer.Option(True, "--figures/--no-figures", help="Write the summary figures."),
    out: Path = typer.Option(..., "--out", help="Output folder: sweep.json, table/ (Parquet), sweep-<key>.png. "
                             "A rerun into the same folder skips the finished rows."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object (row counts, table, timing, "
                                 "figures)."),
    quiet: bool = typer.Option(False, "--quiet", help="No progress output."),
) -> None:
    """Run a scenario over a grid of field values and/or seeded Monte-Carlo samples on Dask, writing one
    Parquet table (a part file per finished task; a rerun skips finished rows) and summary figures."""
    with error_boundary(as_json):
        # Dask and matplotlib are imported here, not at start-up: every other command starts without them
        from uavgames.sweep.figures import sweep_figures, write_figures
        from uavgames.sweep.run import run_sweep

        if scheduler is not None and workers is not None:
            raise SweepError("--workers sets the size of the embedded cluster; with --scheduler the scheduler's "
                             "own workers run the sweep: drop one of them")
        spec = build_spec(scenario, grid, samples, seed, set_)
        with progress_bar(f"sweep {spec.name}", as_json=as_json, quiet=quiet) as cb:
            outcome = run_sweep(spec, out, scheduler=scheduler, workers=workers or DEFAULT_WORKERS,
                                batch_size=batch_size, progress=cb)
        try:
            figs = write_figures(sweep_figures(spec, outcome.table, metric or None), outcome.folder) if figures else []
        except SweepError as exc:
            raise SweepError(f"{exc}. The table is complete ({outcome.table_path}); rerun with another --metric to "
                             "draw the figures (the finished rows are skipped)") from None
        payload = summary(spec, outcome, figs)
    if as_json:
        emit_json(payload)
        return
    con = Console()
    rows = payload["rows"]
    con.print(f"{spec.name}: {rows['in_table']}/{rows['total']} rows in {payload['table']} "
              f"(ran {rows['ran']}, skipped {rows['skipped']} finished, {rows['errors']} with errors) "
              f"in {outcome.timings['total_s']:.1f} s")
    for f in figs:
        margin = ", ".join("delay-independent" if m is None else f"delay margin {m:.4g} s" for m in f.margins)
        con.print(f"  wrote {f.path}" + (f" ({margin})" if margin else ""))
