"""Figures of scenario ``hinf-f16`` (cf. the seed's Figs 20-25).

Built with :class:`matplotlib.figure.Figure` (no pyplot); they draw an
:class:`~uavgames.hinf.f16_run.F16Run` and compute nothing.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from uavgames.core.outputs import atomic_path, inside
from uavgames.hinf.f16_run import F16Run, f16_run

__all__ = ["hinf_f16_figures", "write_f16_figures"]

_DPI = 120
_OUT = ("r [deg/s]", "p [deg/s]", "beta [deg]", "phi [deg]")


def _save(fig: Figure, path: Path) -> Path:
    """Write ``fig`` as a PNG to a temporary name beside ``path`` and rename it (never half a file)."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=_DPI, format="png")
    fig.clear()
    return path


def _outputs(t, y, title: str) -> Figure:
    fig = Figure(figsize=(7.5, 4.5), layout="constrained")
    ax = fig.add_subplot()
    for j, name in enumerate(_OUT):
        ax.plot(t, y[:, j], label=name, lw=1.4)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("output y")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right")
    fig.suptitle(title)
    return fig


def _gain_history(ax, designs, attr: str, labels: list[str]) -> None:
    styles = ("-", "--", ":")
    for d, lab, ls in zip(designs, labels, styles):
        H = np.array([getattr(h, attr) for h in d.history])  # (iters, rows, cols)
        k = np.arange(1, H.shape[0] + 1)
        for i in range(H.shape[1]):
            for j in range(H.shape[2]):
                ax.plot(k, H[:, i, j], ls=ls, marker="o", ms=3, lw=1.2,
                        color=f"C{(i * H.shape[2] + j) % 10}",
                        label=f"{lab} [{i + 1},{j + 1}]" if d is designs[0] else None)
    ax.set_xlabel("iteration k")
    ax.grid(True, alpha=0.3)


def _gain_figure(designs, attr: str, labels: list[str], ylabel: str, title: str) -> Figure:
    """Entries of each design's gain ``attr`` per iteration (Figs 22-24)."""
    fig = Figure(figsize=(8, 4.8), layout="constrained")
    ax = fig.add_subplot()
    _gain_history(ax, designs, attr, labels)
    ax.set_ylabel(ylabel)
    ax.legend(ncol=4, fontsize=7, loc="upper right")
    fig.suptitle(title)
    return fig


def write_f16_figures(run: F16Run, out_dir: str | os.PathLike) -> list[Path]:
    """Write the six PNGs of ``run`` to ``out_dir`` and return their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    paths.append(_save(_outputs(run.t, run.y_open, "Fig. 20: response with no control (u = 0, d = 0)"),
                       inside(out, "fig20_open_loop.png")))
    paths.append(_save(_outputs(run.t, run.y_nash,
                                "Fig. 21: Nash OPFB gains (4.30), worst-case disturbance d = N y (4.31)"),
                       inside(out, "fig21_nash_worst_case.png")))

    paths.append(_save(_gain_figure([run.alg1, run.alg2], "K", ["Alg. 1", "Alg. 2"], "entries of K_o = F_k C+",
                                    "Fig. 22: convergence of K_o, Algorithm 1 (solid) and Algorithm 2 (dashed)"),
                       inside(out, "fig22_alg1_alg2_K.png")))
    paths.append(_save(_gain_figure([run.alg1], "N", ["Alg. 1"], "entries of N_o = N_k C+",
                                    "Fig. 23: convergence of N_o, Algorithm 1"), inside(out, "fig23_alg1_N.png")))
    paths.append(_save(_gain_figure([run.alg3], "K", ["Alg. 3"], "entries of K_o = F_(k+1) C+",
                                    f"Fig. 24: convergence of K_o, Algorithm 3 (data only, "
                                    f"{run.alg3.extras['n_groups']} groups)"), inside(out, "fig24_alg3_K.png")))

    fig = Figure(figsize=(8, 7), layout="constrained")
    ax1, ax2 = fig.subplots(2, 1)
    for j, name in enumerate(_OUT):
        ax1.plot(run.t, run.y_alg4[:, j], label=name, lw=1.4)
    ax1.set_xlabel("t [s]")
    ax1.set_ylabel("output y")
    ax1.grid(True, alpha=0.3)
    ax1.legend(loc="upper right")
    ax2.semilogy(np.arange(1, run.alg4_error.size + 1), run.alg4_error, marker="o")
    ax2.set_xlabel("iteration k")
    ax2.set_ylabel("||F~_k O - K*||_2")
    ax2.grid(True, which="both", alpha=0.3)
    fig.suptitle(f"Fig. 25: Algorithm 4 (output data, Q = {run.alg4.extras['k']} C'C, "
                 f"nu = {run.alg4.extras['n_blocks']} blocks): u = -F~ Y, d = G~ Y")
    paths.append(_save(fig, inside(out, "fig25_alg4.png")))
    return paths


def hinf_f16_figures(out_dir: str | os.PathLike) -> list[Path]:
    """Compute :func:`~uavgames.hinf.f16_run.f16_run` and write Figs 20-25 as PNGs into ``out_dir``."""
    return write_f16_figures(f16_run(), out_dir)
