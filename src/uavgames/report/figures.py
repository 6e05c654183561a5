"""Tracking figures of a simulation result (cf. the seed's Figs 4, 5, 9, 10).

Figures are built with :class:`matplotlib.figure.Figure` and written with
``Figure.savefig``; no pyplot state and no backend switching are involved,
so this module is safe to import next to interactive pyplot code.
"""

from __future__ import annotations

import os
import pathlib

import numpy as np
from matplotlib import colormaps
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from uavgames.core.outputs import atomic_path, inside
from uavgames.models.layout import EULER, POS
from uavgames.sim.result import SimResult

__all__ = ["tracking_figures"]

_DPI = 120


def _colors(n: int) -> list:
    if n <= 10:
        cmap = colormaps["tab10"]
        return [cmap(i) for i in range(n)]
    cmap = colormaps["viridis"]
    return [cmap(i / max(n - 1, 1)) for i in range(n)]


def _title(fig: Figure, title: str, what: str) -> None:
    fig.suptitle(f"{title} — {what}" if title else what)


def _save(fig: Figure, path: pathlib.Path) -> pathlib.Path:
    """Write ``fig`` as a PNG to a temporary name beside ``path`` and rename it (never half a file)."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=_DPI, format="png")
    fig.clear()
    return path


def _legend_handles(colors: list, with_desired: bool, names: list[str] | None = None) -> tuple[list, list]:
    handles = [Line2D([], [], color=c, lw=1.5) for c in colors]
    labels = list(names) if names is not None else [f"UAV {j + 1}" for j in range(len(colors))]
    if with_desired:
        handles.append(Line2D([], [], color="0.3", ls="--", lw=1.2))
        labels.append("desired")
    return handles, labels


def _actual_vs_desired(actual, desired, t, comps, unit, colors, names, title, what, path) -> pathlib.Path:
    """Three stacked panels, one per component: each agent solid, its desired value dashed."""
    fig = Figure(figsize=(8.0, 7.0), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    for c, (axc, name) in enumerate(zip(axes, comps)):
        for j in range(actual.shape[1]):
            axc.plot(t, actual[:, j, c], color=colors[j], lw=1.5)
            axc.plot(t, desired[:, j, c], color=colors[j], ls="--", lw=1.0)
        axc.set_ylabel(f"{name} [{unit}]")
        axc.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    axes[0].legend(*_legend_handles(colors, True, names), loc="best", fontsize="small", ncol=2)
    _title(fig, title, what)
    return _save(fig, path)


def tracking_figures(
    result: SimResult,
    out_dir: str | os.PathLike,
    *,
    prefix: str = "",
    title: str = "",
    names: list[str] | None = None,
) -> list[pathlib.Path]:
    """Write PNG tracking figures of a simulation result.

    Parameters
    ----------
    result : SimResult
        Simulation trajectory (K samples, N agents).
    out_dir : str or os.PathLike
        Output directory (created if missing).
    prefix : str, optional
        Prepended to each file name, e.g. ``"run1_"`` gives
        ``run1_path3d.png``.
    title : str, optional
        Figure title prefix.
    names : list of str, optional
        Legend label of each agent (default ``"UAV 1"``, ``"UAV 2"``, ...).

    Returns
    -------
    list of pathlib.Path
        The written files, in order: ``path3d.png`` (3-D path of each agent,
        desired path dashed), ``position.png`` (x, y, z and desired vs time),
        ``attitude.png`` (Euler angles and desired angles [deg] vs time) and
        ``controls.png`` (torques tau_phi, tau_theta, tau_psi and thrust vs
        time).

    Notes
    -----
    Actual curves are solid, desired curves dashed in the same colour; each
    agent is labelled ``"UAV 1"``, ``"UAV 2"``, ...  Non-finite samples
    (diverged runs) are simply not drawn.
    """
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t = np.asarray(result.t, dtype=float)
    states = np.asarray(result.states, dtype=float)
    n = states.shape[1]
    pos = states[:, :, POS]
    eta_deg = np.degrees(states[:, :, EULER])
    pos_ref = np.asarray(result.pos_ref, dtype=float)
    eta_des_deg = np.degrees(np.asarray(result.euler_des, dtype=float))
    torque = np.asarray(result.torque, dtype=float)
    thrust = np.asarray(result.thrust, dtype=float)
    colors = _colors(n)
    paths: list[pathlib.Path] = []

    # (a) 3-D path
    fig = Figure(figsize=(7.0, 6.0), layout="constrained")
    ax = fig.add_subplot(projection="3d")
    for j in range(n):
        ax.plot(pos[:, j, 0], pos[:, j, 1], pos[:, j, 2], color=colors[j], lw=1.5)
        ax.plot(
            pos_ref[:, j, 0], pos_ref[:, j, 1], pos_ref[:, j, 2],
            color=colors[j], ls="--", lw=1.0, alpha=0.8,
        )
        if len(t):
            ax.scatter(*pos[0, j], color=colors[j], marker="o", s=15)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.legend(*_legend_handles(colors, True, names), loc="upper left", fontsize="small")
    _title(fig, title, "3-D path")
    paths.append(_save(fig, inside(out, f"{prefix}path3d.png")))

    # (b) position vs time, (c) attitude vs time
    paths.append(_actual_vs_desired(pos, pos_ref, t, ("x", "y", "z"), "m", colors, names, title, "position",
                                    inside(out, f"{prefix}position.png")))
    paths.append(_actual_vs_desired(eta_deg, eta_des_deg, t, ("roll phi", "pitch theta", "yaw psi"), "deg",
                                    colors, names, title, "Euler angles", inside(out, f"{prefix}attitude.png")))

    # (d) controls vs time
    fig = Figure(figsize=(8.0, 8.0), layout="constrained")
    axes = fig.subplots(4, 1, sharex=True)
    labels = ("tau_phi [N m]", "tau_theta [N m]", "tau_psi [N m]")
    for c in range(3):
        for j in range(n):
            axes[c].plot(t, torque[:, j, c], color=colors[j], lw=1.2)
        axes[c].set_ylabel(labels[c])
    for j in range(n):
        axes[3].plot(t, thrust[:, j], color=colors[j], lw=1.2)
    axes[3].set_ylabel("thrust mu [N]")
    for axc in axes:
        axc.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    axes[0].legend(*_legend_handles(colors, False, names), loc="best", fontsize="small", ncol=2)
    _title(fig, title, "control inputs")
    paths.append(_save(fig, inside(out, f"{prefix}controls.png")))

    return paths


def formation_figures(
    result: SimResult,
    out_dir: str | os.PathLike,
    *,
    prefix: str = "",
    title: str = "",
    names: list[str] | None = None,
    seed_form=None,
) -> list[pathlib.Path]:
    """Formation figures (seed Figs 6-8, 12-15): ``formation_error.png`` -- each
    follower's offset-corrected formation error ``|xi_0 + Delta_i - xi_i|`` and
    the leader's tracking error vs time; and, when the run carries the seed's
    linear error equation (``seed_form``, a :class:`~uavgames.delay.simulate.DDEResult`), ``seed_form.png`` -- the norm
    of its error state vs time (log scale)."""
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t = np.asarray(result.t, dtype=float)
    err = np.linalg.norm(np.asarray(result.position_error, dtype=float), axis=-1)
    n = err.shape[1]
    colors = _colors(n)
    labels = list(names) if names is not None else ["leader"] + [f"follower {i}" for i in range(1, n)]
    paths: list[pathlib.Path] = []
    fig = Figure(figsize=(8.0, 4.5), layout="constrained")
    ax = fig.add_subplot()
    for j in range(n):
        ls = ":" if j == 0 else "-"
        what = " (tracking)" if j == 0 else ""
        ax.plot(t, err[:, j], color=colors[j], ls=ls, lw=1.4, label=labels[j] + what)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("formation error [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    _title(fig, title, "formation error |xi_0 + Delta_i - xi_i|")
    paths.append(_save(fig, inside(out, f"{prefix}formation_error.png")))
    dde = seed_form
    if dde is not None:
        fig = Figure(figsize=(8.0, 4.0), layout="constrained")
        ax = fig.add_subplot()
        nrm = np.linalg.norm(dde.x, axis=1)
        ax.semilogy(dde.t, np.maximum(nrm, 1e-300), color="C3", lw=1.4)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("|x^c(t)|")
        ax.grid(True, which="both", alpha=0.3)
        _title(fig, title, "seed's error equation (2.48)/(2.52)")
        paths.append(_save(fig, inside(out, f"{prefix}seed_form.png")))
    return paths
