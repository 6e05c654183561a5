"""Figures of a pursuit game like the seed's Figs 17-18: positions, |delta| and velocities (PNG)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from uavgames.core.outputs import atomic_path, inside, safe_stem

__all__ = ["pursuit_figures"]

_DPI = 110
_AXES = ("x", "y", "z")


def _save(fig: Figure, path: Path) -> Path:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=_DPI, format="png")
    fig.clear()
    return path


def pursuit_figures(result, out_dir: Path) -> list[Path]:
    """``<name>-positions.png`` (Fig. 17 a/b: both paths in 3-D), ``<name>-distance.png`` (Fig. 17
    c/d: ``|delta|`` and the capture radius) and ``<name>-velocities.png`` (Fig. 18 a: per axis,
    with the bounds ``+-lambda``)."""
    g, scn = result.game, result.config
    stem, title = safe_stem(scn.name), scn.title
    t, xp, xe, d = g.t, g.xi_p[:, 0], g.xi_e[:, 0], np.linalg.norm(g.delta[:, 0], axis=-1)
    paths = []
    fig = Figure(figsize=(7, 6), layout="constrained")
    ax = fig.add_subplot(projection="3d")
    ax.plot(*xp.T, color="C3", lw=1.6, label="pursuer")
    ax.plot(*xe.T, color="C0", lw=1.6, label="evader")
    ax.scatter(*xp[0], color="C3", marker="o")
    ax.scatter(*xe[0], color="C0", marker="o")
    ax.set_xlabel("x [m]"), ax.set_ylabel("y [m]"), ax.set_zlabel("z [m]")
    ax.legend()
    fig.suptitle(f"{title}: positions of the players")
    paths.append(_save(fig, inside(out_dir, f"{stem}-positions.png")))

    fig = Figure(figsize=(8, 4), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(t, d, color="k", lw=1.5, label="|delta| (3.10)")
    ax.axhline(g.capture_radius, color="C2", ls="--", label="capture radius r_p + r_e")
    ax.set_xlabel("time [s]"), ax.set_ylabel("distance [m]")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.suptitle(f"{title}: {result.message}")
    paths.append(_save(fig, inside(out_dir, f"{stem}-distance.png")))

    fig = Figure(figsize=(8, 6.5), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    lam_p, lam_e = result.value.game.lam_p, result.value.game.lam_e
    for j, ax in enumerate(axes):
        ax.plot(t, g.v_p[:, 0, j], color="C3", lw=1.4, label="pursuer")
        ax.plot(t, g.v_e[:, 0, j], color="C0", lw=1.4, label="evader")
        for lam, c in ((lam_p, "C3"), (lam_e, "C0")):
            ax.axhline(lam, color=c, ls=":", lw=0.8)
            ax.axhline(-lam, color=c, ls=":", lw=0.8)
        ax.set_ylabel(f"v_{_AXES[j]} [m/s]")
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="upper right")
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"{title}: velocities (dotted: the bounds +-lambda)")
    paths.append(_save(fig, inside(out_dir, f"{stem}-velocities.png")))
    if result.irl is not None:
        paths.append(_weights_figure(result.irl, title, inside(out_dir, f"{stem}-critic_weights.png")))
    return paths


def _weights_figure(irl, title: str, path: Path) -> Path:
    """Fig. 18 (h): the critic's weights over every game played while learning."""
    fig = Figure(figsize=(8, 4.5), layout="constrained")
    ax = fig.add_subplot()
    games = np.arange(irl.episode_weights.shape[0])
    fns = irl.basis.functions  # one weight per function when the axes are tied, else per axis group
    labels = fns if irl.W.size == len(fns) else [f"W{i + 1}" for i in range(irl.W.size)]
    for i, name in enumerate(labels):
        ax.plot(games, irl.episode_weights[:, i], lw=1.3, label=name)
    ax.set_xlabel("game played while learning")
    ax.set_ylabel("critic weight (3.45)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small", ncol=3)
    fig.suptitle(f"{title}: critic weights at the end of each game")
    return _save(fig, path)
