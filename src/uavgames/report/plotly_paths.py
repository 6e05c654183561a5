"""Interactive 3-D path figure (plotly) of a simulation result, for ``report.html``."""

from __future__ import annotations

import numpy as np
import plotly.colors
import plotly.graph_objects as go

from uavgames.errors import ParameterError
from uavgames.models.layout import NAMES, POS, X, Y, Z
from uavgames.sim.result import SimResult

__all__ = ["path3d_figure", "MAX_POINTS"]

#: most samples per trace (decimated evenly, first and last sample kept)
MAX_POINTS = 2000
_DECIMALS = 4  # 0.1 mm: plenty for a plot, keeps the JSON small


def _decimate(idx: np.ndarray, max_points: int) -> np.ndarray:
    if len(idx) <= max_points:
        return idx
    keep = np.unique(np.round(np.linspace(0, len(idx) - 1, max_points)).astype(int))
    return idx[keep]


def _coords(a: np.ndarray) -> list:
    """Rounded plain floats; non-finite samples (a diverged run) become ``None`` (a gap in the line)."""
    r = np.round(a, _DECIMALS)
    return [float(v) if np.isfinite(v) else None for v in r]


def path3d_figure(result: SimResult, names: list[str] | None = None, title: str = "", *,
                  max_points: int = MAX_POINTS) -> dict:
    """Plotly figure dict of each agent's 3-D path (solid) and desired path (dashed, same colour).

    Parameters
    ----------
    result : SimResult
        ``result.position`` and ``result.pos_ref`` are (K, N, 3); only each
        agent's valid samples (``result.valid``) are drawn.
    names : list of str, optional
        Legend label of each agent (default ``"UAV 1"``, ``"UAV 2"``, ...).
    title : str, optional
        Figure title.
    max_points : int, optional
        Most points per trace (default :data:`MAX_POINTS`).

    Returns
    -------
    dict
        ``{"data": [...], "layout": {...}}`` with plain lists (``fig.to_dict()``),
        ready for :class:`uavgames.report.html.ReportSection`.
    """

    if max_points < 2:
        raise ParameterError("path3d_figure: max_points must be at least 2")
    pos = np.asarray(result.position, dtype=float)
    ref = np.asarray(result.pos_ref, dtype=float)
    valid = np.asarray(result.valid, dtype=bool)
    n = pos.shape[1]
    labels = list(names) if names is not None else [f"UAV {j + 1}" for j in range(n)]
    if len(labels) != n:
        raise ParameterError(f"path3d_figure: {len(labels)} names for {n} agents")
    palette = plotly.colors.qualitative.Plotly
    fig = go.Figure()
    for j in range(n):
        idx = _decimate(np.flatnonzero(valid[:, j]), max_points)
        color = palette[j % len(palette)]
        for arr, dash, width, label in ((pos, "solid", 4, labels[j]), (ref, "dash", 2, f"{labels[j]} desired")):
            fig.add_trace(go.Scatter3d(
                x=_coords(arr[idx, j, X]), y=_coords(arr[idx, j, Y]), z=_coords(arr[idx, j, Z]),
                mode="lines", name=label, legendgroup=f"agent-{j}",
                line={"color": color, "width": width, "dash": dash},
            ))
    ax = NAMES[POS]
    fig.update_layout(
        title={"text": title} if title else None,
        scene={"xaxis": {"title": {"text": f"{ax[X]} [m]"}}, "yaxis": {"title": {"text": f"{ax[Y]} [m]"}},
               "zaxis": {"title": {"text": f"{ax[Z]} [m]"}}, "aspectmode": "data"},
        margin={"l": 0, "r": 0, "t": 40 if title else 10, "b": 0},
        legend={"itemsizing": "constant"},
        template="plotly_white",
    )
    return fig.to_dict()
