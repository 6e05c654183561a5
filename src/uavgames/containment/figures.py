"""Figures of a containment game like the seed's Figs 28-33 (PNG).

:func:`build_figures` returns the matplotlib figures (tests read their plotted data);
:func:`containment_figures` saves them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from uavgames.core.outputs import atomic_path, inside, safe_stem

__all__ = ["build_figures", "containment_figures", "MAX_LINES"]

_DPI = 110
#: followers drawn in the time plots (all of them are drawn in the 3-D paths)
MAX_LINES = 10


def _paths(result) -> Figure:
    tr, scn = result.trajectory, result.config
    fig = Figure(figsize=(7, 6), layout="constrained")
    ax = fig.add_subplot(projection="3d")
    L = tr.leaders[:, :3]
    for i in range(tr.state.shape[1]):
        p = tr.positions[:, i]
        ax.plot(*p.T, lw=1.3, color=f"C{i % 10}", label=f"follower {i + 1}" if i < MAX_LINES else None)
        ax.scatter(*p[0], color=f"C{i % 10}", marker="o", s=12)
    ax.scatter(*L.T, color="k", marker="^", s=50, label="leaders")
    if L.shape[0] > 1:
        ring = np.vstack([L, L[:1]])
        ax.plot(*ring.T, color="k", lw=0.8, ls="--", label="leader polygon")
    ax.set_xlabel("x [m]"), ax.set_ylabel("y [m]"), ax.set_zlabel("z [m]")
    ax.legend(fontsize=8)
    fig.suptitle(f"{scn.title}: paths (Fig. 28)")
    return fig


def _errors(result) -> Figure:
    tr, scn = result.trajectory, result.config
    fig = Figure(figsize=(8, 6.5), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    n = min(tr.state.shape[1], MAX_LINES)
    for j, (ax, name) in enumerate(zip(axes, ("x", "y", "z"))):
        for i in range(n):
            ax.plot(tr.t, tr.xi[:, i, j], lw=1.2, color=f"C{i % 10}", label=f"follower {i + 1}")
        ax.set_ylabel(f"xi_{name} [m]")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8, ncol=min(n, 5))
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"{scn.title}: output containment position error (5.4) (Fig. 29)")
    return fig


def _attitude(result) -> Figure:
    tr, scn = result.trajectory, result.config
    fig = Figure(figsize=(8, 8), layout="constrained")
    axes = fig.subplots(4, 1, sharex=True)
    n = min(tr.state.shape[1], MAX_LINES)
    series = ((tr.euler[..., 1], "theta [rad]"), (tr.euler[..., 0], "phi [rad]"), (tr.euler[..., 2], "psi [rad]"),
              (tr.thrust, "thrust mu [N]"))
    for ax, (data, label) in zip(axes, series):
        for i in range(n):
            ax.plot(tr.t, data[:, i], lw=1.1, color=f"C{i % 10}", label=f"follower {i + 1}")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    lim = result.built.sim.tilt_limit
    for ax in axes[:2]:
        ax.axhline(lim, color="k", ls=":", lw=0.8)
        ax.axhline(-lim, color="k", ls=":", lw=0.8)
    axes[3].axhline(result.built.params.weight, color="k", ls="--", lw=0.8, label="m g")
    axes[0].legend(fontsize=8, ncol=min(n, 5))
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"{scn.title}: Euler angles and total thrust (Figs 30-33)")
    return fig


def _hull(result) -> Figure:
    scn = result.config
    fig = Figure(figsize=(8, 4), layout="constrained")
    ax = fig.add_subplot()
    n = min(result.hull_distance.shape[1], MAX_LINES)
    for i in range(n):
        ax.semilogy(result.hull_t, np.maximum(result.hull_distance[:, i], 1e-12), lw=1.2, color=f"C{i % 10}",
                    label=f"follower {i + 1}")
    ax.set_xlabel("time [s]"), ax.set_ylabel("dist(y_i, conv(leaders)) [m]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, ncol=min(n, 5))
    fig.suptitle(f"{scn.title}: distance to the leaders' convex hull (Definition 2)")
    return fig


def build_figures(result) -> dict[str, Figure]:
    """``{suffix: Figure}``: ``paths``, ``errors``, ``attitude``, ``hull``."""
    return {"paths": _paths(result), "errors": _errors(result), "attitude": _attitude(result), "hull": _hull(result)}


def containment_figures(result, out_dir: Path) -> list[Path]:
    """Save :func:`build_figures` as ``<name>-<suffix>.png``."""
    stem = safe_stem(result.config.name)
    paths = []
    for suffix, fig in build_figures(result).items():
        path = inside(out_dir, f"{stem}-{suffix}.png")
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=_DPI, format="png")
        fig.clear()
        paths.append(path)
    return paths
