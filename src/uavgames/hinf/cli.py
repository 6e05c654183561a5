"""``uavgames hinf``: H-infinity static OPFB design from the command line.

``design PLANT [--method nash|suboptimal|alg1|alg2|alg3|alg4] [--gamma G] [--set key=value ...] [--json]``
and ``gamma-star PLANT [--json]``.  PLANT is a YAML plant file (see
:mod:`uavgames.hinf.plant_files`) or a built-in name (``f16-lateral``, ``example-4state``).  With
``--json`` exactly one JSON object is printed (also on a named error:
``{"error": ClassName, "message": ...}`` with exit code 2).
"""

from __future__ import annotations

from typing import Optional

import numpy as np
import typer

from uavgames.core.cli import emit_json, error_boundary
from uavgames.errors import ScenarioError

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="H-infinity static output-feedback design (seed chapter 4).")


def _fmt(M) -> str:
    return np.array2string(np.asarray(M), precision=4, suppress_small=True, max_line_width=120)


@app.command()
def design(
    plant: str = typer.Argument(..., help="Plant YAML file or built-in name (f16-lateral)."),
    method: str = typer.Option("nash", "--method", help="nash | suboptimal | alg1 | alg2 | alg3 | alg4"),
    gamma: Optional[float] = typer.Option(None, "--gamma", help="Attenuation level (overrides the file's gamma)."),
    set_: list[str] = typer.Option([], "--set", help="Override a field: dotted.key=value (value parsed as YAML)."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object."),
) -> None:
    """Design the gains with one method and print them with their certificate."""
    from uavgames.hinf.plant_files import load_plant  # the designs (python-control): imported when used
    from uavgames.hinf.workflow import METHODS
    from uavgames.hinf.workflow import design as run_design

    with error_boundary(as_json):
        if method not in METHODS:
            raise ScenarioError(f"unknown --method {method!r}; choose one of {', '.join(METHODS)}.")
        pl, learning, algorithm = load_plant(plant, set_, gamma)
        result = run_design(pl, method, learning=learning, algorithm=algorithm)
    out = result.to_dict()
    if as_json:
        emit_json(out)
        return
    c = out["certificate"]
    typer.echo(f"{pl.name}: method {method}, gamma = {pl.gamma:g}, {out['iterations']} iteration(s), "
               f"converged = {out['converged']}")
    typer.echo(f"K (u = -K {result.feedback}) =\n{_fmt(result.K)}")
    typer.echo(f"N (d = N {result.feedback}) =\n{_fmt(result.N)}")
    typer.echo(f"stable: {c['stable']}  (max Re eig {c['max_real_eig']:.4g}); worst case: "
               f"{c['stable_worst_case']} ({c['max_real_eig_worst_case']:.4g})")
    l2 = "inf" if c["l2_gain"] is None else f"{c['l2_gain']:.6g}"
    typer.echo(f"L2 gain d -> z: {l2} (gamma {c['gamma']:g}); sufficient condition BR^-1B' >= 2 gamma^-2 DD': "
               f"{c['sufficient_condition']}; cost tr(P X0) = {c['cost']:.6g}")


@app.command("gamma-star")
def gamma_star(
    plant: str = typer.Argument(..., help="Plant YAML file or built-in name (f16-lateral)."),
    set_: list[str] = typer.Option([], "--set", help="Override a field: dotted.key=value."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object."),
) -> None:
    """Critical attenuation levels: the GARE's and the Kleinman algorithms' sufficient condition."""
    from uavgames.hinf.gamma_star import critical_levels  # imported when used
    from uavgames.hinf.plant_files import load_plant

    with error_boundary(as_json):
        pl, _, _ = load_plant(plant, set_)
        levels = critical_levels(pl)
    out = {"plant": pl.name, "gamma": pl.gamma, **levels.to_dict()}
    if as_json:
        emit_json(out)
        return

    def s(v):
        return "none" if v is None else f"{v:.6g}"

    typer.echo(f"{pl.name}:")
    typer.echo(f"  gamma* (stabilizing PSD GARE solution exists):         {s(out['gamma_star'])}")
    typer.echo(f"  gamma* (B R^-1 B' >= 2 gamma^-2 D D', Algorithms 1-2):  {s(out['gamma_star_kleinman'])}")
    typer.echo(f"  gamma  (B R^-1 B' >= gamma^-2 D D', Theorem 6):         {s(out['gamma_star_theorem6'])}")
    typer.echo(f"  L2 gain of the Nash OPFB loop at gamma = {pl.gamma:g}:  {s(out['opfb_l2_gain'])}")
    typer.echo(f"  smallest gamma with Nash OPFB L2 gain <= gamma:         {s(out['opfb_crossing'])}")
