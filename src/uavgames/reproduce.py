"""``uavgames reproduce``: every kind's rows (seed claim, ours, independent check, verdict)
and the self-contained ``report.html``.

The rows live with their kinds (``<kind>/rows.py``); this module only collects
them in registry order, runs them, and writes the report.  Every verdict is
computed; none is copied from the seed.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from uavgames.core.registry import all_kinds, get_kind, run_builtin
from uavgames.core.verdict import Row
from uavgames.errors import ScenarioError
from uavgames.report.html import ReportSection, write_report
from uavgames.report.plotly_paths import path3d_figure

__all__ = ["experiments", "run_rows", "write_report_dir"]


def experiments() -> dict[str, Callable[[], Row]]:
    """Every registered kind's rows, by experiment name, in registry order."""
    out: dict[str, Callable[[], Row]] = {}
    for kind in all_kinds():
        clash = set(out) & set(kind.rows)
        if clash:
            raise RuntimeError(f"kind {kind.name!r} repeats experiment names {sorted(clash)}")
        out.update(kind.rows)
    return out


def run_rows(only: list[str] | None = None, progress: Callable[..., None] | None = None) -> list[Row]:
    """Run the named experiments (all by default); ``progress(fraction, next_label)`` after each row."""
    table = experiments()
    names = list(table) if not only else list(only)
    unknown = [n for n in names if n not in table]
    if unknown:
        raise ScenarioError(f"unknown experiment(s) {unknown}; choose from {list(table)}")
    rows = []
    for i, n in enumerate(names):
        if progress is not None:
            progress(i / len(names), f"reproduce {i + 1}/{len(names)}: {n}")
        rows.append(table[n]())
    if progress is not None:
        progress(1.0, "reproduce: done")
    return rows


def write_report_dir(rows: list[Row], out_dir: Path) -> Path:
    """Write each backing run's files under ``out_dir/<scenario>/`` and ``out_dir/report.html``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    sections = []
    for name in dict.fromkeys(r.scenario for r in rows if r.scenario):
        result = run_builtin(name)
        paths = get_kind(result.config.kind).write(result, out_dir / name)
        sim = getattr(result, "sim", None)
        plotly = () if sim is None else (path3d_figure(sim, names=getattr(result, "names", None),
                                                       title=f"{result.config.title}: 3-D paths"),)
        sections.append(ReportSection(id=name, title=result.config.title,
                                      pngs=tuple(Path(p) for p in paths if Path(p).suffix == ".png"),
                                      plotly=plotly, summary=result.to_dict()))
    table = [{**r.to_dict(), "equation": r.equation, "section": r.scenario} for r in rows]
    return write_report(out_dir / "report.html", table, sections)
