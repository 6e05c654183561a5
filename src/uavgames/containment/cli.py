"""``uavgames containment ...``: verbs of kind ``containment`` beyond ``run``.

``analyze SCENARIO [--set key=value ...] [--json]`` (also ``uavgames analyze SCENARIO``).
"""

from __future__ import annotations

import typer

from uavgames.core.cli import emit_json, error_boundary, print_mapping
from uavgames.core.registry import load_scenario

__all__ = ["app", "analyze", "print_analysis"]

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Multi-leader / multi-follower output containment game on quadrotors (seed chapter 5).")

def print_analysis(out: dict) -> None:
    print_mapping(f"{out['scenario']}: containment game", out)


@app.command()
def analyze(
    scenario: str = typer.Argument(..., help="Containment scenario file or built-in name."),
    set_: list[str] = typer.Option([], "--set", help="Override a field: dotted.key=value."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object (unbounded values are null)."),
) -> None:
    """Graph facts, Nash OPFB gains and the certificates of the whole follower group."""
    from uavgames.containment.analysis import analyze_containment  # imported when used

    with error_boundary(as_json):
        out = analyze_containment(load_scenario(scenario, set_))
    if as_json:
        emit_json(out)
    else:
        print_analysis(out)
