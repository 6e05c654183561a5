"""One self-contained ``report.html`` for ``uavgames reproduce``.

The file needs no network: plotly.js is inlined once (from the installed
``plotly`` package, only when a section has a plotly figure), PNGs are
base64 ``data:`` URIs, each run's summary is a strict-JSON block
(:func:`uavgames.core.jsonio.dumps`), and every piece of text goes through
:func:`html.escape`.  The output is byte-deterministic for the same inputs
(no dates, no absolute paths, no random ids).

A small inline script records every JS error, unhandled promise rejection and
failed resource load into ``<pre id="js-errors">`` (hidden while empty), so a
headless browser test can read them from the dumped DOM; each plotly figure
``<div class="plotly-figure">`` gets ``data-rendered="true"`` once
``Plotly.newPlot`` has resolved.
"""

from __future__ import annotations

import base64
import dataclasses
import html
import os
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import plotly.offline

from uavgames import __version__
from uavgames.core.jsonio import dumps
from uavgames.errors import ParameterError

__all__ = ["ReportSection", "write_report", "render_report", "VERDICTS"]

#: verdict -> its meaning (the legend); a row's verdict must be one of these
VERDICTS: dict[str, str] = {
    "holds": "our computation and an independent check agree with the seed's claim",
    "fails": "the claim is false (a counterexample, an infeasible LMI, an unstable root, a failed run)",
    "differs": "the claim is true in kind but a printed number or stated range is not what we compute",
}
_COLUMNS = ("experiment", "seed", "ours", "check", "verdict")
_RESERVED_IDS = frozenset({"js-errors", "report-header", "report-legend", "report-rows", "report-sections"})
_ID_RE = re.compile(r"[A-Za-z][A-Za-z0-9_.:-]*\Z")
_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_PLOTLY_CONFIG = {"displaylogo": False, "responsive": True}


@dataclass(frozen=True)
class ReportSection:
    """One section of the report: a run's figures and summary.

    Attributes
    ----------
    id : str
        HTML id (letters, digits, ``_.:-``; starts with a letter); rows link to ``#<id>``.
    title : str
        Section heading.
    pngs : tuple of Path
        PNG files, embedded as ``data:image/png;base64`` images (captioned by file name).
    plotly : tuple of dict
        Plotly figure dicts (``fig.to_dict()`` / ``fig.to_plotly_json()``, or
        :func:`uavgames.report.plotly_paths.path3d_figure`); an optional
        ``"config"`` key is merged over ``{"displaylogo": false, "responsive": true}``.
    summary : Mapping or None
        Shown as pretty-printed strict JSON (numpy converted, non-finite -> ``null``).
    """

    id: str
    title: str
    pngs: tuple[Path, ...] = ()
    plotly: tuple[dict, ...] = ()  # plotly figure dicts (fig.to_plotly_json() / fig.to_dict())
    summary: Mapping | None = None


_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",sans-serif;margin:1.5em auto;max-width:80em;padding:0 1em;
color:#222}
h1{margin-bottom:.2em}table{border-collapse:collapse;width:100%;margin:1em 0}
th,td{border:1px solid #ccc;padding:.35em .5em;vertical-align:top;text-align:left}th{background:#f0f0f0}
td.verdict{font-weight:600;text-align:center;white-space:nowrap}
.verdict-holds{background:#d4edda;color:#155724}.verdict-fails{background:#f8d7da;color:#721c24}
.verdict-differs{background:#fff3cd;color:#7a5b00}
#report-legend dt{display:inline-block;min-width:5em;padding:.1em .4em;text-align:center;font-weight:600}
#report-legend dd{display:inline;margin:0 0 0 .5em}#report-legend div{margin:.2em 0}
section.run{border-top:2px solid #ddd;margin-top:2em}
figure{margin:1em 0}figure img{max-width:100%;height:auto;border:1px solid #eee}
div.plotly-figure{width:100%;height:36em}pre.json{background:#f7f7f7;padding:.8em;overflow:auto}
#js-errors{color:#721c24;background:#f8d7da;padding:.5em}
"""

# first script in <body>: capture-phase 'error' also sees failed <img>/<script> loads
_ERROR_HOOK = """(function(){
var box=document.getElementById('js-errors');
function rec(m){box.textContent+=m+'\\n';box.hidden=false;}
window.__reportError=rec;
window.addEventListener('error',function(e){
if(e.target&&e.target!==window&&e.target.tagName){
rec('resource failed: <'+e.target.tagName.toLowerCase()+'> '+String(e.target.src||e.target.href||'').slice(0,80));
}else{rec('error: '+e.message+' at '+e.filename+':'+e.lineno+':'+e.colno);}
},true);
window.addEventListener('unhandledrejection',function(e){
var r=e.reason;rec('unhandledrejection: '+(r&&r.stack?r.stack:String(r)));});
})();"""

_RENDER = """(function(){
var divs=document.querySelectorAll('div.plotly-figure');
for(var i=0;i<divs.length;i++){(function(el){
try{
var fig=JSON.parse(document.getElementById(el.id+'-data').textContent);
var cfg=Object.assign({},%s,fig.config||{});
Plotly.newPlot(el,fig.data||[],fig.layout||{},cfg).then(function(){el.setAttribute('data-rendered','true');},
function(err){window.__reportError('plotly '+el.id+': '+(err&&err.stack?err.stack:String(err)));});
}catch(err){window.__reportError('plotly '+el.id+': '+(err&&err.stack?err.stack:String(err)));}
})(divs[i]);}
})();""" % dumps(_PLOTLY_CONFIG)


def _e(v: Any) -> str:
    return html.escape(str(getattr(v, "value", v)), quote=True)


def _row_dict(row: Any) -> Mapping:
    if isinstance(row, Mapping):
        return row
    if dataclasses.is_dataclass(row) and not isinstance(row, type):
        return dataclasses.asdict(row)
    raise TypeError(f"write_report: a row must be a mapping or a dataclass, not {type(row).__name__}")


def _script_json(v: Any) -> str:
    """Strict JSON safe inside ``<script type="application/json">`` (``<``, ``>``, ``&`` only occur in strings)."""
    return dumps(v).replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def _png_uri(path: Path) -> str:
    data = Path(path).read_bytes()
    if not data.startswith(_PNG_SIGNATURE):
        raise ParameterError(f"write_report: {path} is not a PNG file")
    return "data:image/png;base64," + base64.b64encode(data).decode("ascii")


def _check_sections(sections: Sequence[ReportSection]) -> None:
    seen: set[str] = set()
    for s in sections:
        if not _ID_RE.match(s.id) or s.id in _RESERVED_IDS or s.id.startswith("plotly-"):
            raise ParameterError(f"write_report: bad section id {s.id!r} (letters, digits, _.:- from a letter; "
                             f"not 'plotly-*' or one of {sorted(_RESERVED_IDS)})")
        if s.id in seen:
            raise ParameterError(f"write_report: duplicate section id {s.id!r}")
        seen.add(s.id)


def _table(rows: list[Mapping], section_ids: set[str], seed_label: str) -> list[str]:
    with_eq = any(r.get("equation") not in (None, "") for r in rows)
    heads = ["experiment"] + (["equation"] if with_eq else []) + [seed_label, "ours", "independent check", "verdict"]
    out = ['<table id="report-rows">', "<thead><tr>" + "".join(f"<th>{_e(h)}</th>" for h in heads) + "</tr></thead>",
           "<tbody>"]
    for i, r in enumerate(rows):
        missing = [k for k in _COLUMNS if k not in r]
        if missing:
            raise ParameterError(f"write_report: row {i} lacks {missing}")
        verdict = str(getattr(r["verdict"], "value", r["verdict"]))
        if verdict not in VERDICTS:
            raise ParameterError(f"write_report: row {i} verdict {verdict!r} is not one of {sorted(VERDICTS)}")
        sec = r.get("section")
        if sec is not None and sec not in section_ids:
            raise ParameterError(f"write_report: row {i} links to section {sec!r}, which is not given")
        exp = f'<a href="#{_e(sec)}">{_e(r["experiment"])}</a>' if sec is not None else _e(r["experiment"])
        eq = [_e(r.get("equation") or "")] if with_eq else []
        cells = [exp, *eq] + [_e(r[k]) for k in ("seed", "ours", "check")]
        out.append(f'<tr class="row-{verdict}">' + "".join(f"<td>{c}</td>" for c in cells)
                   + f'<td class="verdict verdict-{verdict}">{_e(verdict)}</td></tr>')
    out += ["</tbody>", "</table>"]
    return out


def _section(k: int, s: ReportSection) -> list[str]:
    out = [f'<section class="run" id="{_e(s.id)}">', f"<h2>{_e(s.title)}</h2>"]
    for p in s.pngs:
        name = _e(Path(p).name)
        out.append(f'<figure><img src="{_png_uri(Path(p))}" alt="{name}"><figcaption>{name}</figcaption></figure>')
    for j, fig in enumerate(s.plotly):
        div = f"plotly-{k}-{j}"
        out.append(f'<div class="plotly-figure" id="{div}"></div>')
        out.append(f'<script type="application/json" id="{div}-data">{_script_json(fig)}</script>')
    if s.summary is not None:
        out.append(f"<details open><summary>summary (JSON)</summary><pre class=\"json\">"
                   f"{_e(dumps(s.summary, indent=2))}</pre></details>")
    out.append("</section>")
    return out


def render_report(rows: Sequence[Any], sections: Sequence[ReportSection] = (), *,
                  title: str = "uavgames reproduce", seed_label: str = "seed") -> str:
    """The report's HTML text (see :func:`write_report`)."""

    sections = tuple(sections)
    _check_sections(sections)
    rows = [_row_dict(r) for r in rows]
    table = _table(rows, {s.id for s in sections}, seed_label)  # validates rows
    counts = {v: sum(str(getattr(r["verdict"], "value", r["verdict"])) == v for r in rows) for v in VERDICTS}
    need_plotly = any(s.plotly for s in sections)
    out = ["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
           '<meta name="viewport" content="width=device-width, initial-scale=1">',
           f"<title>{_e(title)}</title>", f"<style>{_CSS}</style>", "</head>", "<body>",
           '<pre id="js-errors" hidden></pre>', f"<script>{_ERROR_HOOK}</script>",
           '<header id="report-header">', f"<h1>{_e(title)}</h1>",
           f"<p>uavgames {_e(__version__)}: {len(rows)} rows, "
           + ", ".join(f"{counts[v]} {_e(v)}" for v in VERDICTS) + ". Every verdict comes from our computation "
           "and its independent check, never from the seed's wording.</p>", "</header>",
           '<dl id="report-legend">']
    out += [f'<div><dt class="verdict-{v}">{_e(v)}</dt><dd>{_e(m)}</dd></div>' for v, m in VERDICTS.items()]
    out.append("</dl>")
    out += table
    if sections:
        out.append('<nav id="report-sections"><h2>Runs</h2><ul>'
                   + "".join(f'<li><a href="#{_e(s.id)}">{_e(s.title)}</a></li>' for s in sections) + "</ul></nav>")
    if need_plotly:

        js = plotly.offline.get_plotlyjs()
        if "</script" in js.lower() or "<!--" in js:
            raise RuntimeError("write_report: the installed plotly.js contains '</script' or '<!--'; cannot inline it")
        out.append(f"<script>{js}</script>")
    for k, s in enumerate(sections):
        out += _section(k, s)
    if need_plotly:
        out.append(f"<script>{_RENDER}</script>")
    out += ["</body>", "</html>", ""]
    return "\n".join(out)


def write_report(path: str | os.PathLike, rows: Sequence[Any], sections: Sequence[ReportSection] = (), *,
                 title: str = "uavgames reproduce", seed_label: str = "seed") -> Path:
    """Write one self-contained HTML report atomically (temp file + rename) and return its path.

    Parameters
    ----------
    path : path-like
        The ``.html`` file to write; its directory must exist.
    rows : sequence of mappings (or dataclasses such as ``Row``)
        Keys ``experiment, seed, ours, check, verdict`` (verdict one of
        :data:`VERDICTS`, a ``str`` enum is fine) and optional ``equation``
        (shown as a column when any row has one) and ``section`` (the id of a
        :class:`ReportSection`; the experiment cell links to ``#<id>``).
    sections : sequence of ReportSection
        Runs with figures and summaries, in order.
    title : str
        Page title and heading.
    seed_label : str
        Header of the column of the seed's claims.

    Raises
    ------
    ValueError
        Missing row key, unknown verdict, link to a missing section, bad or
        duplicate section id, or a "PNG" that is not one.
    """
    path = Path(path)
    text = render_report(rows, sections, title=title, seed_label=seed_label)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
