"""``uavgames fly SCENARIO ...`` (the master) and ``uavgames vehicle ...`` (one virtual vehicle).

``fly`` takes a formation scenario (file or built-in name): its agents become vehicles, its leader
path the TRACK_PATH phase, its ``sim.t_final`` the end of the path (seconds after take-off).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Optional

import typer

from uavgames.core.cli import EXIT_INTERRUPTED, emit_json, error_boundary, print_mapping, progress_bar
from uavgames.core.registry import load_scenario
from uavgames.errors import ScenarioError

__all__ = ["fly", "vehicle", "parse_address"]


def parse_address(text: str, what: str) -> tuple[str, int]:
    """``udpout:HOST:PORT`` or ``HOST:PORT`` -> (host, port)."""
    body = text[len("udpout:"):] if text.startswith("udpout:") else text
    host, sep, port = body.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ScenarioError(f"{what} {text!r} is not udpout:HOST:PORT or HOST:PORT (e.g. udpout:127.0.0.1:14550)")
    return host, int(port)


def fly(
    scenario: str = typer.Argument(..., help="Formation scenario file or built-in name (e.g. formation-directed)."),
    loss: float = typer.Option(0.0, "--loss", help="Bernoulli loss probability of every UDP datagram, in [0, 1)."),
    jitter_ms: float = typer.Option(0.0, "--jitter-ms", help="Uniform extra delay of every datagram, 0..J ms."),
    gcs: Optional[str] = typer.Option(None, "--gcs", help="Mirror telemetry to a ground station: udpout:HOST:PORT."),
    time_scale: float = typer.Option(1.0, "--time-scale", help="Flight time per wall time (tests fly faster)."),
    mocap_noise: float = typer.Option(0.0, "--mocap-noise", help="Std of motion-capture position noise [m]."),
    seed: int = typer.Option(0, "--seed", help="Seed of the link impairments and the noise."),
    connect: list[str] = typer.Option([], "--connect", help="A running vehicle's HOST:PORT, once per agent, leader "
                                      "first (real vehicles); nothing is spawned then."),
    mocap_port: int = typer.Option(0, "--mocap-port", help="UDP port motion capture streams to (with --connect)."),
    out: Optional[Path] = typer.Option(None, "--out", help="Folder of the flight log (default ./out/<name>)."),
    set_: list[str] = typer.Option([], "--set", help="Override a scenario field: dotted.key=value."),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object: vehicles, links, FSM timelines."),
    quiet: bool = typer.Option(False, "--quiet", help="No progress output."),
) -> None:
    """Fly a formation on virtual vehicles over MAVLink 2 / UDP: take-off, hover, track, SafeLand."""
    from uavgames.flight.master import FlyOptions
    from uavgames.flight.master import fly as run_flight

    with error_boundary(as_json):
        scn = load_scenario(scenario, set_)
        if scn.kind != "formation":
            raise ScenarioError(f"`fly` flies formation scenarios; {scn.name!r} is of kind {scn.kind!r}")
        opts = FlyOptions(loss=loss, jitter_ms=jitter_ms, gcs=None if gcs is None else parse_address(gcs, "--gcs"),
                          time_scale=time_scale, mocap_noise=mocap_noise, seed=seed,
                          connect=tuple(parse_address(a, "--connect") for a in connect), mocap_port=mocap_port,
                          out_dir=out if out is not None else Path("out") / scn.name)
        with progress_bar(f"fly {scn.name}", as_json=as_json, quiet=quiet) as cb:
            report = run_flight(scn, opts, cb)
    out_d = report.to_dict()
    if as_json:
        emit_json(out_d)
    else:
        print_mapping(f"{scn.name}: flight ({out_d['exit_reason']})",
                      {v["name"]: f"{v['final_state']}, formation rms {v['formation_rms_error_m']}"
                       for v in out_d["vehicles"]} | {"tick": out_d["tick"], "log": out_d["log"]})
    if report.exit_reason == "interrupted":
        raise typer.Exit(code=EXIT_INTERRUPTED)


def vehicle(ctx: typer.Context) -> None:
    """One virtual vehicle (``uavgames vehicle --help`` lists its options)."""
    from uavgames.flight.vehicle import main

    sys.exit(main(ctx.args))
