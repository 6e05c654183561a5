"""The ``uavgames`` command: mounts each scenario kind's sub-app; errors are handled once
(:func:`uavgames.core.cli.error_boundary`).

``uavgames run SCENARIO [--out DIR] [--set key=value ...] [--json]`` (any kind),
``uavgames scenarios``, ``uavgames reproduce [--only NAME] [--out DIR] [--json]``, and
``uavgames fly SCENARIO`` / ``uavgames vehicle`` (the flight stack, :mod:`uavgames.flight`),
``uavgames <kind> ...`` for each kind's own verbs (``uavgames formation analyze``,
``uavgames hinf design``); ``uavgames analyze SCENARIO`` runs the analysis of the scenario's kind
(``formation``: delay-stability certificates; ``containment``: graph facts, gains, global certificate).

With ``--json`` exactly one strict-JSON object is printed on stdout (also on error:
``{"error": ..., "message": ...}`` with exit code 2) and no progress bar.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from uavgames.core.cli import emit_json, error_boundary, print_mapping, progress_bar
from uavgames.core.registry import KINDS, builtin_names, get_kind, kind_app, load_scenario
from uavgames.core.runner import run_to_folder
from uavgames.core.verdict import HOLDS
from uavgames.errors import ScenarioError
from uavgames.flight import cli as flight_cli
from uavgames.sweep import cli as sweep_cli

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Multi-UAV distributed control and differential games (seed reproduction and design).")

for _name in KINDS:  # each kind's sub-app, without importing the kind's numerics (they load when a command runs)
    _sub = kind_app(_name)
    if _sub is not None:
        app.add_typer(_sub, name=_name, help=_sub.info.help)


@app.command()
def analyze(
    scenario: str = typer.Argument(..., help="Scenario file or built-in name (kind formation or containment)."),
    model: Optional[str] = typer.Option(None, "--model", help="Formations only: seed (2.48)/(2.52) or physical "
                                        "(per-link); default: seed if the scenario enables seed_form, else physical."),
    set_: list[str] = typer.Option([], "--set", help="Override a field: dotted.key=value."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object (unbounded values are null)."),
) -> None:
    """The analysis of the scenario's kind: delay-stability certificates of a formation (Theorems 2-4, exact
    roots, delay margin) or the containment game's graph facts, gains and global certificate."""
    with error_boundary(as_json):
        scn = load_scenario(scenario, set_)
        kind = get_kind(scn.kind)
        if kind.analyze is None:
            having = ", ".join(k for k in KINDS if get_kind(k).analyze is not None)
            raise ScenarioError(f"scenario '{scn.name}' is of kind '{scn.kind}', which has no analysis; "
                                f"`analyze` takes scenarios of kind {having}")
        out = kind.analyze(scn, **({"model": model} if model is not None else {}))
    if as_json:
        emit_json(out)
    else:
        print_mapping(f"{out['scenario']}: {scn.kind} analysis", out, skip=("scenario",))


app.command("fly")(flight_cli.fly)
app.command("vehicle", context_settings={"allow_extra_args": True, "ignore_unknown_options": True,
                                         "help_option_names": []})(flight_cli.vehicle)
app.command("sweep")(sweep_cli.sweep)


@app.command(context_settings={"allow_extra_args": True})
def bench(
    ctx: typer.Context,
    agents: list[int] = typer.Option([1, 100, 1000, 10000], "--agents", help="Agent counts: --agents 1 100 1000."),
    repeat: int = typer.Option(3, "--repeat", min=1, help="Timed runs per size; the best is kept."),
    memory: bool = typer.Option(True, "--memory/--no-memory", help="Also measure peak memory per agent "
                                "(fresh processes, 1,000 and 10,000 agents)."),
    memory_seconds: float = typer.Option(2.0, "--memory-seconds", min=0.002, help="Simulated seconds of the "
                                         "memory runs (60 for the 10,000-agent minute)."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object."),
    quiet: bool = typer.Option(False, "--quiet", help="No progress output."),
) -> None:
    """Speed and memory of the simulation core on this machine: fast path vs numpy reference (and Crazyflow
    with the optional extra "bench" installed), one 500 Hz tick of a 100-agent formation, memory per agent.  Figures
    are measured in this run; read the ratios (shared machines are noisy)."""
    from uavgames.bench import run_bench

    with error_boundary(as_json):
        extra = list(ctx.args)  # --agents 1 100 1000: click takes the first, the others arrive here
        if not all(a.isdigit() for a in extra):
            raise ScenarioError(f"unexpected arguments {extra}: bench takes --agents N [N ...] and the options "
                                "of `uavgames bench --help`")
        agents = list(agents) + [int(a) for a in extra]
        if any(n < 1 or n > 100_000 for n in agents):
            raise ScenarioError(f"--agents must lie in 1..100000; got {agents}")
        sizes = sorted(set(agents))
        with progress_bar("bench", as_json=as_json, quiet=quiet) as cb:
            def step(n: int) -> None:
                if cb is not None:
                    cb((sizes.index(n) + 1) / len(sizes), f"bench: {n} agents done")

            out = run_bench(sizes, repeat=repeat, memory=memory, memory_seconds=memory_seconds, progress=step)
    if as_json:
        emit_json(out)
        return
    table = Table(title="uavgames bench: agent-steps per second (one agent-step = one 2 ms control period)")
    for col in ("agents", "fast", "fast, metrics only", "numpy reference", "ratio", "max |diff|"):
        table.add_column(col, justify="right")
    for r in out["sim"]:
        table.add_row(str(r["agents"]), f"{r['agent_steps_per_s']:.3g}", f"{r['agent_steps_per_s_metrics_only']:.3g}",
                      f"{r['reference_agent_steps_per_s']:.3g}", f"{r['ratio']:.1f}", f"{r['max_abs_diff']:.1e}")
    console = Console()
    console.print(table)
    ft = out["formation_tick"]
    console.print(f"one 500 Hz tick of a {ft['agents']}-agent formation: p50 {ft['p50_ms']:.3f} ms, "
                  f"p99 {ft['p99_ms']:.3f} ms")
    for m in out["memory"]:
        if "error" in m:
            console.print(f"memory, {m['agents']} agents ({m['samples']} samples): {m['error']}")
        else:
            console.print(f"memory, {m['agents']} agents, {m['seconds']:g} s, samples {m['samples']}: peak "
                          f"{m['peak_rss_bytes'] / 2**20:.0f} MiB, {m['bytes_per_agent'] / 1024:.1f} KiB per agent")
    if not out["crazyflow_installed"]:
        console.print(escape("Crazyflow: not installed (pip install 'uavgames[bench]' to compare)"))
    for c in out["crazyflow"]:
        console.print(f"Crazyflow, {c['worlds']} worlds: {c['world_steps_per_s']:.3g} world-steps/s; uavgames fast "
                      f"path (metrics only) is {c['ratio']:.2f}x that")


def _fmt(v) -> str:
    if isinstance(v, (list, tuple)):
        return ", ".join(_fmt(x) for x in v)
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


@app.command()
def run(
    scenario: str = typer.Argument(..., help="Scenario file (YAML) or built-in name (see `uavgames scenarios`)."),
    out: Optional[Path] = typer.Option(None, "--out", help="Output folder (default: ./out/<scenario name>)."),
    set_: list[str] = typer.Option([], "--set", help="Override a field: dotted.key=value (value parsed as YAML)."),
    as_json: bool = typer.Option(False, "--json",
                                 help="Print one JSON object (scenario, exit_reason, metrics, outputs)."),
    quiet: bool = typer.Option(False, "--quiet", help="No progress output (off a terminal: a line every few seconds)."),
) -> None:
    """Run a scenario of any kind and write its MCAP log, figures and summary (exit code 130 / 143 after
    SIGINT / SIGTERM, with everything computed until then written; see uavgames.core.runner)."""
    with error_boundary(as_json):
        scn = load_scenario(scenario, set_)
        out_dir = out if out is not None else Path("out") / scn.name
        with progress_bar(scn.name, as_json=as_json, quiet=quiet) as cb:
            result, written = run_to_folder(scn, out_dir, progress=cb)
        outputs = [str(p) for p in written.files]
    summary = {**result.to_dict(), "outputs": outputs}
    if as_json:
        emit_json(summary)
    else:
        table = Table(title=f"{scn.name}: {summary['exit_reason']}")
        table.add_column("metric")
        table.add_column("value", justify="right")
        for k, v in summary["metrics"].items():
            table.add_row(k, _fmt(v))
        Console().print(table)
        Console().print(summary["message"])
        for p in outputs:
            Console().print(f"  wrote {p}")
    if written.exit_code:
        raise typer.Exit(code=written.exit_code)


@app.command()
def scenarios() -> None:
    """List the built-in scenarios."""
    for name in builtin_names():
        print(f"{name:28s} {load_scenario(name).description}")


@app.command()
def reproduce(
    only: list[str] = typer.Option([], "--only", help="Run only this experiment (repeatable)."),
    out: Optional[Path] = typer.Option(None, "--out", help="Also write report.html (and each run's files) here."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object with the rows."),
    quiet: bool = typer.Option(False, "--quiet", help="No progress output (off a terminal: a line every few seconds)."),
) -> None:
    """Run the seed experiments implemented so far and print seed vs ours with verdicts."""
    from uavgames.reproduce import run_rows, write_report_dir  # every kind's rows: imported when used

    with error_boundary(as_json):
        with progress_bar("reproduce", as_json=as_json, quiet=quiet) as cb:
            rows = run_rows(only or None, progress=cb)
        report = write_report_dir(rows, out) if out is not None else None
    if as_json:
        emit_json({"rows": [r.to_dict() for r in rows], **({"report": str(report)} if report else {})})
        return
    table = Table(title="uavgames reproduce", show_lines=True)
    for col in ("experiment", "seed", "ours", "independent check", "verdict"):
        table.add_column(col)
    for r in rows:
        color = "green" if r.verdict is HOLDS else "red"
        table.add_row(*(escape(x) for x in (r.experiment, r.seed, r.ours, r.check)), f"[{color}]{r.verdict.value}[/]")
    Console(width=max(160, Console().width)).print(table)
    if report is not None:
        Console().print(f"wrote {report}")


def main() -> None:  # console-script entry point
    app()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
