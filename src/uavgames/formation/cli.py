"""``uavgames formation ...``: verbs of kind ``formation`` beyond ``run``.

``analyze SCENARIO [--model seed|physical] [--set key=value ...] [--json]`` (also ``uavgames analyze``).
"""

from __future__ import annotations

from typing import Optional

import typer

from uavgames.core.cli import emit_json, error_boundary, print_mapping
from uavgames.core.registry import load_scenario

__all__ = ["app", "analyze", "print_analysis"]

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Formation flight over digraphs with delays and packet loss (seed chapter 2).")


@app.command()
def analyze(
    scenario: str = typer.Argument(..., help="Formation scenario file or built-in name."),
    model: Optional[str] = typer.Option(None, "--model", help="seed (2.48)/(2.52) or physical (per-link); "
                                        "default: seed if the scenario enables seed_form, else physical."),
    set_: list[str] = typer.Option([], "--set", help="Override a field: dotted.key=value."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object (unbounded values are null)."),
) -> None:
    """Delay-stability certificates of a formation: Theorems 2-4, exact roots, delay margin."""
    from uavgames.formation.analysis import analyze_formation  # the delay toolkit: imported when used

    with error_boundary(as_json):
        out = analyze_formation(load_scenario(scenario, set_), model)
    if as_json:
        emit_json(out)
    else:
        print_analysis(out)


def print_analysis(out: dict) -> None:
    print_mapping(f"{out['scenario']}: {out['model']}", out, skip=("scenario", "model"), width=10**9)
