"""Summary figures of a sweep: each chosen metric vs each numeric grid key.

For every numeric grid key ``k`` and every chosen metric ``m`` (``--metric``, else :data:`DEFAULT_METRICS`
of the kind, else the first numeric metric) the figure shows, per value of ``k``, the mean of ``m`` over
the rows with that value (all other grid keys and samples), its standard deviation as error bars and the
min-max range as a band.  When the sweep has exactly one other grid key with at most :data:`MAX_SERIES`
values, each of its values is its own line.  Rows whose metric is null (an error row, a non-finite value)
are left out of the statistics.

For a sweep over a delay key of a kind with an analysis (:data:`DELAY_MODELS`: a formation's
``links.delay.tau`` -> the physical link model, ``seed_form.tau`` -> the seed's form), the kind's
``analyze(scenario, model=...)`` gives the computed delay margin (``delay_margin_s``), drawn as a vertical
line (one analysis per value combination of the other grid keys, at most :data:`MAX_ANALYSES`).

:func:`sweep_figures` returns :class:`SweepFigure` objects holding the plotted arrays and the matplotlib
``Figure``; :func:`write_figures` writes them as PNG files (temporary name + rename).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
from matplotlib.figure import Figure

from uavgames.core.outputs import atomic_path, inside
from uavgames.core.registry import get_kind, validate
from uavgames.errors import SweepError, UavgamesError
from uavgames.sweep.spec import SweepSpec, canonical
from uavgames.sweep.store import METRIC_PREFIX

__all__ = ["DEFAULT_METRICS", "DELAY_MODELS", "MAX_SERIES", "MAX_ANALYSES", "Series", "SweepFigure",
           "sweep_figures", "write_figures", "pick_metrics", "delay_margins"]

#: metrics plotted by default, per kind (those present in the table)
DEFAULT_METRICS: dict[str, tuple[str, ...]] = {
    "formation": ("worst_rms_formation_error_m", "seed_form_growth_rate_per_s"),
    "single": ("rms_position_error_m",),
    "pursuit": ("capture_time_s",),
    "containment": ("final_containment_error",),
}
#: (kind, grid key) -> the ``model`` option of the kind's ``analyze`` whose ``delay_margin_s`` applies
DELAY_MODELS: dict[tuple[str, str], str] = {
    ("formation", "links.delay.tau"): "physical",
    ("formation", "seed_form.tau"): "seed",
}
#: one line per value of the one other grid key when it has at most this many values
MAX_SERIES = 8
#: most analyses run for the delay-margin lines
MAX_ANALYSES = 8
_DPI = 110


@dataclass(frozen=True)
class Series:
    """The statistics of one line: per ``x`` value, mean, std, min, max and count of finite metric values."""

    label: str
    x: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    count: np.ndarray


@dataclass(frozen=True)
class SweepFigure:
    """One figure: ``key`` on the x axis, one panel per metric (``series[metric]``), the delay margins drawn
    (``margins``; None: the analysis says delay-independent), ``note`` about them, the Figure, its file."""

    key: str
    metrics: tuple[str, ...]
    series: dict
    margins: tuple
    note: str | None
    figure: Figure
    path: Path | None = None


def _numeric_metrics(table: pa.Table) -> list[str]:
    return [n[len(METRIC_PREFIX):] for n, t in zip(table.column_names, table.schema.types)
            if n.startswith(METRIC_PREFIX) and pa.types.is_floating(t)]


def pick_metrics(spec: SweepSpec, table: pa.Table, metrics: list[str] | None = None) -> tuple[str, ...]:
    """The metrics to plot: ``metrics`` (each must be a numeric column), else the kind's defaults present in
    the table, else its first numeric metric."""
    numeric = _numeric_metrics(table)
    if metrics:
        missing = [m for m in metrics if m not in numeric]
        if missing:
            raise SweepError(f"--metric {missing[0]}: no numeric metric of that name in the table; numeric metrics: "
                             f"{', '.join(numeric) or '(none)'}")
        return tuple(metrics)
    chosen = tuple(m for m in DEFAULT_METRICS.get(spec.kind, ()) if m in numeric)
    return chosen or tuple(numeric[:1])


def _floats(table: pa.Table, name: str) -> np.ndarray:
    return np.array([np.nan if v is None else float(v) for v in table.column(name).to_pylist()], dtype=float)


def _stats(label: str, x: np.ndarray, y: np.ndarray) -> Series:
    xs = np.unique(x[np.isfinite(x)])
    cols = []
    for xv in xs:
        v = y[(x == xv) & np.isfinite(y)]
        cols.append((v.mean(), v.std(), v.min(), v.max(), v.size) if v.size else (np.nan,) * 4 + (0,))
    arr = np.array(cols, dtype=float).reshape(-1, 5)
    return Series(label, xs, arr[:, 0], arr[:, 1], arr[:, 2], arr[:, 3], arr[:, 4].astype(int))


def _split_axis(spec: SweepSpec, key: str):
    others = [a for a in spec.axes if a.key != key]
    return others[0] if len(others) == 1 and len(others[0].values) <= MAX_SERIES else None


def _same(a: float | None, b: float | None) -> bool:
    if a is None or b is None:
        return a is b
    return abs(a - b) <= 1e-9 * max(1.0, abs(a))


def delay_margins(spec: SweepSpec, key: str) -> tuple[tuple, str | None]:
    """The computed delay margins for a delay grid key (``((), None)`` when the key is not one)."""
    model = DELAY_MODELS.get((spec.kind, key))
    kind = get_kind(spec.kind)
    if model is None or kind.analyze is None:
        return (), None
    seen, margins = set(), []
    points = []
    for p in spec.points:
        other = canonical([kv for kv in p.params if kv[0] != key])
        if other not in seen:
            seen.add(other)
            points.append(p)
    note = None if len(points) <= MAX_ANALYSES else f"margins of the first {MAX_ANALYSES} of {len(points)} cases"
    for p in points[:MAX_ANALYSES]:
        try:
            out = kind.analyze(validate(p.data, spec.where), model=model)
        except UavgamesError as exc:
            return (), f"no delay margin: {type(exc).__name__}: {exc}"
        m = out.get("delay_margin_s")
        if not any(_same(m, x) for x in margins):
            margins.append(m)
    if margins == [None]:
        note = f"delay-independent ({model} model): no finite delay margin"
    return tuple(margins), note


def _panel(ax, key: str, metric: str, lines: list[Series], margins: tuple, model: str | None) -> None:
    for s in lines:
        ax.fill_between(s.x, s.lo, s.hi, alpha=0.15)
        ax.errorbar(s.x, s.mean, yerr=s.std, marker="o", ms=3, capsize=2, label=s.label if len(lines) > 1 else None)
    for m in margins:
        if m is not None:
            ax.axvline(m, color="k", ls="--", lw=1.2, label=f"delay margin {m:.4g} s ({model} model)")
    ax.set_ylabel(metric)
    lo = min((float(np.nanmin(s.lo)) for s in lines), default=0.0)
    hi = max((float(np.nanmax(s.hi)) for s in lines), default=0.0)
    if lo > 0 and hi / lo > 1e3:  # a positive metric over more than three decades: log scale (e.g. errors
        ax.set_yscale("log")      # that decay below a stability boundary and grow above it)
    ax.grid(True, alpha=0.3)
    if len(lines) > 1 or any(m is not None for m in margins):
        ax.legend(fontsize=7)


def _one_figure(spec: SweepSpec, table: pa.Table, key: str, metrics: tuple[str, ...], analyze: bool) -> SweepFigure:
    x = _floats(table, key)
    split = _split_axis(spec, key)
    margins, note = delay_margins(spec, key) if analyze else ((), None)
    series: dict[str, list[Series]] = {}
    for m in metrics:
        y = _floats(table, METRIC_PREFIX + m)
        if split is None:
            series[m] = [_stats("all", x, y)]
        else:
            col = table.column(split.key).to_pylist()
            series[m] = [_stats(f"{split.key}={v}", x[mask], y[mask])
                         for v in dict.fromkeys(col) for mask in [np.array([c == v for c in col], dtype=bool)]]
    fig = Figure(figsize=(7, 2.6 * len(metrics) + 0.8))
    axes = fig.subplots(len(metrics), 1, sharex=True, squeeze=False)[:, 0]
    for ax, m in zip(axes, metrics):
        _panel(ax, key, m, series[m], margins, DELAY_MODELS.get((spec.kind, key)))
    axes[-1].set_xlabel(key)
    n = len(table)
    fig.suptitle(f"{spec.name}: {', '.join(metrics)} vs {key}\n(mean, std bars, min-max band; {n} runs"
                 f"{'; ' + note if note else ''})", fontsize=9)
    fig.tight_layout()
    return SweepFigure(key, metrics, series, margins, note, fig)


def sweep_figures(spec: SweepSpec, table: pa.Table, metrics: list[str] | None = None,
                  analyze: bool = True) -> list[SweepFigure]:
    """One figure per numeric grid key (none for a sweep without one, or without a numeric metric)."""
    if len(table) == 0:
        return []
    chosen = pick_metrics(spec, table, metrics)
    if not chosen:
        return []
    return [_one_figure(spec, table, a.key, chosen, analyze) for a in spec.axes if a.numeric]


def write_figures(figures: list[SweepFigure], folder: Path) -> list[SweepFigure]:
    """Write each figure as ``sweep-<key>.png`` in ``folder``; returns them with their ``path``."""
    out = []
    for f in figures:
        path = inside(folder, f"sweep-{f.key}.png")
        with atomic_path(path) as tmp:
            f.figure.savefig(tmp, dpi=_DPI, format="png")
        out.append(SweepFigure(f.key, f.metrics, f.series, f.margins, f.note, f.figure, path))
    return out

