"""Tests of uavgames.report.html (the self-contained report.html) and its plotly path figure.

The browser test renders a real report in headless Chromium (Debian package
``chromium``; ``.ci/run`` installs it) and reads the dumped DOM: it fails, not
skips, when Chromium is missing.
"""

from __future__ import annotations

import base64
import os
import shutil
import signal
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from uavgames.models.layout import N_STATE, POS
from uavgames.report.html import VERDICTS, ReportSection, render_report, write_report
from uavgames.report.plotly_paths import path3d_figure
from uavgames.sim.result import ExitReason, SimResult

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
CHROMIUM_TIMEOUT_S = 120
VOID = frozenset({"area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source", "track",
                  "wbr", "param"})


# --------------------------------------------------------------------------- a tiny DOM


class Node:
    def __init__(self, tag: str, attrs: dict, parent: "Node | None"):
        self.tag, self.attrs, self.parent, self.children, self.text = tag, attrs, parent, [], []

    @property
    def classes(self) -> set[str]:
        return set((self.attrs.get("class") or "").split())

    def iter(self):
        yield self
        for c in self.children:
            yield from c.iter()

    def find_id(self, id_: str) -> "Node | None":
        return next((n for n in self.iter() if n.attrs.get("id") == id_), None)

    def find_all(self, tag: str | None = None, cls: str | None = None) -> list["Node"]:
        return [n for n in self.iter() if (tag is None or n.tag == tag) and (cls is None or cls in n.classes)]

    def all_text(self) -> str:
        return "".join("".join(n.text) for n in self.iter())


class DomBuilder(HTMLParser):
    """Element tree of an HTML text; script/style contents are text, never tags."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.root = self.cur = Node("#root", {}, None)

    def handle_starttag(self, tag, attrs):
        node = Node(tag, {k: (v if v is not None else "") for k, v in attrs}, self.cur)
        self.cur.children.append(node)
        if tag not in VOID:
            self.cur = node

    def handle_startendtag(self, tag, attrs):
        self.cur.children.append(Node(tag, {k: (v if v is not None else "") for k, v in attrs}, self.cur))

    def handle_endtag(self, tag):
        n = self.cur
        while n is not None and n.tag != tag:
            n = n.parent
        if n is not None and n.parent is not None:
            self.cur = n.parent

    def handle_data(self, data):
        self.cur.text.append(data)


def parse(text: str) -> Node:
    b = DomBuilder()
    b.feed(text)
    b.close()
    return b.root


# --------------------------------------------------------------------------- inputs


def make_png(path: Path, label: str = "test") -> Path:
    fig = Figure(figsize=(2.0, 1.5))
    ax = fig.add_subplot()
    ax.plot([0, 1, 2], [0, 1, 0])
    ax.set_title(label)
    fig.savefig(path, dpi=50, metadata={"Software": None})  # no version stamp: same bytes every time
    return path


def make_result(k: int = 30, n: int = 2) -> SimResult:
    t = np.arange(k) * 0.01
    states = np.zeros((k, n, N_STATE))
    pos_ref = np.stack([np.stack([np.cos(t + j), np.sin(t + j), 0.1 * t], axis=-1) for j in range(n)], axis=1)
    states[:, :, POS] = pos_ref + 0.01
    z3 = np.zeros((k, n, 3))
    return SimResult(t=t, states=states, pos_ref=pos_ref, vel_ref=z3, force_des=z3, euler_des=z3,
                     thrust=np.zeros((k, n)), torque=z3, rotor_speed=np.zeros((k, n, 4)),
                     exit_reason=ExitReason.FINISHED, message="", dt=0.001, control_dt=0.01)


def rows2(section: str | None = "run-a") -> list[dict]:
    return [
        {"experiment": "hover <script>alert(1)</script>", "equation": "(2.17)", "seed": "a & b", "ours": "1 < 2",
         "check": "\"quoted\" 'x'", "verdict": "holds", "section": section},
        {"experiment": "J Hurwitz", "seed": "s", "ours": "o", "check": "c", "verdict": "differs"},
    ]


def attr_urls(root: Node) -> list[tuple[str, str, str]]:
    return [(n.tag, k, v) for n in root.iter() for k, v in n.attrs.items() if k in ("src", "href", "action")]


# --------------------------------------------------------------------------- unit tests


def test_text_is_escaped(tmp_path):
    text = write_report(tmp_path / "r.html", rows2(), [ReportSection("run-a", "run <b>A</b>")]).read_text()
    assert "<script>alert(1)</script>" not in text
    assert "hover &lt;script&gt;alert(1)&lt;/script&gt;" in text
    assert "a &amp; b" in text and "1 &lt; 2" in text and "&quot;quoted&quot; &#x27;x&#x27;" in text
    assert "run &lt;b&gt;A&lt;/b&gt;" in text
    dom = parse(text)
    cells = [td.all_text() for td in dom.find_id("report-rows").find_all("td")]
    assert "hover <script>alert(1)</script>" in cells  # shown as text
    assert dom.find_all("b") == []


def test_table_columns_links_and_verdict_colours(tmp_path):
    dom = parse(write_report(tmp_path / "r.html", rows2(), [ReportSection("run-a", "A")]).read_text())
    table = dom.find_id("report-rows")
    assert [th.all_text() for th in table.find_all("th")] == [
        "experiment", "equation", "seed", "ours", "independent check", "verdict"]
    trs = table.find_all("tr")[1:]
    assert len(trs) == 2
    assert trs[0].find_all("a")[0].attrs["href"] == "#run-a" and dom.find_id("run-a").tag == "section"
    assert [td.all_text() for td in trs[0].find_all("td")][1] == "(2.17)"
    assert [td.all_text() for td in trs[1].find_all("td")][1] == ""
    verdicts = [td for td in table.find_all("td", cls="verdict")]
    assert [(v.all_text(), "verdict-" + v.all_text() in v.classes) for v in verdicts] == [
        ("holds", True), ("differs", True)]
    legend = dom.find_id("report-legend")
    assert [dt.all_text() for dt in legend.find_all("dt")] == list(VERDICTS)
    no_eq = parse(render_report([dict(rows2()[1])]))
    assert "equation" not in [th.all_text() for th in no_eq.find_all("th")]


def test_pngs_are_data_uris_and_summary_is_strict_json(tmp_path):
    png = make_png(tmp_path / "fig.png")
    summary = {"rms": np.float64(0.25), "gain": float("inf"), "eig": np.array([1.0, float("nan")]), "ok": np.bool_(1)}
    text = write_report(tmp_path / "r.html", rows2(), [ReportSection("run-a", "A", pngs=(png,), summary=summary)]
                        ).read_text()
    dom = parse(text)
    imgs = dom.find_all("img")
    assert len(imgs) == 1
    src = imgs[0].attrs["src"]
    assert src.startswith("data:image/png;base64,")
    assert base64.b64decode(src.split(",", 1)[1]) == png.read_bytes()
    assert str(tmp_path) not in text  # no absolute paths: the file is portable
    pre = dom.find_id("run-a").find_all("pre", cls="json")[0].all_text()
    assert pre == '{\n  "rms": 0.25,\n  "gain": null,\n  "eig": [\n    1.0,\n    null\n  ],\n  "ok": true\n}'
    (tmp_path / "bad.png").write_bytes(b"GIF89a")
    with pytest.raises(ValueError, match="not a PNG"):
        write_report(tmp_path / "r2.html", [], [ReportSection("x", "x", pngs=(tmp_path / "bad.png",))])


def test_plotly_js_inlined_once_and_nothing_fetched(tmp_path):
    import plotly.offline

    js = plotly.offline.get_plotlyjs()
    fig = path3d_figure(make_result(), title="paths </script><b>")
    secs = [ReportSection("run-a", "A", plotly=(fig,)), ReportSection("run-b", "B", plotly=(fig, fig))]
    text = write_report(tmp_path / "r.html", rows2(), secs).read_text()
    assert text.count(js) == 1
    assert text.count("plotly.js v") == 1
    dom = parse(text)
    assert len(dom.find_all("div", cls="plotly-figure")) == 3
    assert "<b>" not in text.replace(js, "")  # the JSON block cannot close its <script>
    for tag, attr, url in attr_urls(dom):
        assert url.startswith(("#", "data:")), (tag, attr, url[:80])
    assert not [n for n in dom.find_all("script") if "src" in n.attrs]
    assert dom.find_all("link") == [] and dom.find_all("iframe") == []
    outside = text.replace(js, "")
    assert "http://" not in outside and "https://" not in outside
    # no plotly figure: no plotly.js at all
    assert "plotly.js v" not in render_report(rows2(None), [ReportSection("run-a", "A")])


def test_deterministic_and_atomic(tmp_path):
    png = make_png(tmp_path / "fig.png")
    secs = [ReportSection("run-a", "A", pngs=(png,), plotly=(path3d_figure(make_result()),),
                          summary={"x": np.arange(3)})]
    a = write_report(tmp_path / "a.html", rows2(), secs).read_bytes()
    b = write_report(tmp_path / "b.html", rows2(), secs).read_bytes()
    assert a == b
    assert write_report(tmp_path / "a.html", rows2(), secs).read_bytes() == a  # overwrite in place
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.html", "b.html", "fig.png"]  # no temp files left


@pytest.mark.parametrize("rows, secs, match", [
    ([{"experiment": "e", "seed": "s", "ours": "o", "check": "c"}], [], "lacks"),
    ([{"experiment": "e", "seed": "s", "ours": "o", "check": "c", "verdict": "maybe"}], [], "verdict"),
    ([{"experiment": "e", "seed": "s", "ours": "o", "check": "c", "verdict": "holds", "section": "zz"}], [],
     "section"),
    ([], [ReportSection("a", "A"), ReportSection("a", "B")], "duplicate"),
    ([], [ReportSection("has space", "A")], "bad section id"),
    ([], [ReportSection("js-errors", "A")], "bad section id"),
])
def test_bad_inputs_raise(tmp_path, rows, secs, match):
    with pytest.raises(ValueError, match=match):
        write_report(tmp_path / "r.html", rows, secs)
    assert not (tmp_path / "r.html").exists()


def test_rows_may_be_dataclasses_with_enum_verdicts(tmp_path):
    import dataclasses
    import enum

    class V(str, enum.Enum):
        FAILS = "fails"

    @dataclasses.dataclass(frozen=True)
    class R:
        experiment: str
        seed: str
        ours: str
        check: str
        verdict: V

    dom = parse(render_report([R("e", "s", "o", "c", V.FAILS)]))
    v = dom.find_all("td", cls="verdict")[0]
    assert v.all_text() == "fails" and "verdict-fails" in v.classes


def test_path3d_figure_traces_and_decimation():
    res = make_result(k=5001, n=2)
    fig = path3d_figure(res, names=["leader", "follower"], title="t", max_points=2000)
    data = fig["data"]
    assert [d["name"] for d in data] == ["leader", "leader desired", "follower", "follower desired"]
    assert [d["line"]["dash"] for d in data] == ["solid", "dash", "solid", "dash"]
    assert all(d["type"] == "scatter3d" and len(d["x"]) == 2000 for d in data)
    pos, ref = res.position, res.pos_ref
    assert data[0]["x"][0] == round(pos[0, 0, 0], 4) and data[0]["z"][-1] == round(pos[-1, 0, 2], 4)
    assert data[3]["y"][-1] == round(ref[-1, 1, 1], 4)
    assert fig["layout"]["scene"]["xaxis"]["title"]["text"] == "x [m]"
    small = path3d_figure(make_result(k=30, n=1))
    assert len(small["data"]) == 2 and len(small["data"][0]["x"]) == 30 and small["data"][0]["name"] == "UAV 1"
    with pytest.raises(ValueError, match="names"):
        path3d_figure(res, names=["one"])


# --------------------------------------------------------------------------- headless Chromium


def chromium_dump(html_file: Path, tmp_path: Path) -> tuple[str, str]:
    """(dumped DOM, stderr) of ``html_file`` in headless Chromium; fails when Chromium is missing."""
    exe = shutil.which("chromium")
    if exe is None:
        pytest.fail("Chromium is not on PATH: install the Debian package `chromium` "
                    "(apt-get install -y --no-install-recommends chromium; .ci/run installs it)")
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader", "--disable-quic",
           "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync",
           "--disable-extensions", "--host-resolver-rules=MAP * ~NOTFOUND", f"--user-data-dir={tmp_path / 'chrome'}",
           "--enable-logging=stderr", "--v=0", "--virtual-time-budget=5000", "--dump-dom", html_file.as_uri()]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        out, err = proc.communicate(timeout=CHROMIUM_TIMEOUT_S)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)  # the browser and its helpers: our own process group
        proc.communicate()
        pytest.fail(f"headless Chromium did not finish in {CHROMIUM_TIMEOUT_S} s")
    assert proc.returncode == 0, f"chromium exited {proc.returncode}:\n{err[-3000:]}"
    return out, err


def assert_rendered_cleanly(dom_text: str, stderr: str, n_rows: int, n_plotly: int) -> Node:
    """The checks of the browser test (shared with any ad-hoc negative check)."""
    dom = parse(dom_text)
    errors = dom.find_id("js-errors")
    assert errors is not None, "no #js-errors element in the dumped DOM"
    assert errors.all_text().strip() == "", f"JS errors recorded in the page:\n{errors.all_text()}"
    uncaught = [ln for ln in stderr.splitlines() if "Uncaught" in ln]
    assert not uncaught, "console errors:\n" + "\n".join(uncaught)
    assert len(dom.find_id("report-rows").find_all("tbody")[0].find_all("tr")) == n_rows
    figs = dom.find_all("div", cls="plotly-figure")
    assert len(figs) == n_plotly
    for f in figs:
        # plotly.js adds the js-plotly-plot class and draws an SVG; a 3-D scene also needs a WebGL canvas
        assert "js-plotly-plot" in f.classes, f"plotly did not render #{f.attrs.get('id')}"
        assert f.attrs.get("data-rendered") == "true", f"Plotly.newPlot did not resolve for #{f.attrs.get('id')}"
        assert f.find_all("svg", cls="main-svg"), "no main-svg in the figure"
        assert f.find_all("canvas"), "no WebGL canvas in the 3-D figure"
        assert "WebGL is not supported" not in f.all_text(), "plotly found no WebGL (SwiftShader) in Chromium"
    return dom


def test_report_renders_in_headless_chromium(tmp_path):
    from uavgames.core.registry import run
    from uavgames.io.scenario import load_scenario

    result = run(load_scenario("single-circle", ["sim.t_final=2"])).sim  # a real (short) SimResult
    png = make_png(tmp_path / "path.png", "single-circle")
    section = ReportSection("single-circle", "single-circle, 2 s", pngs=(png,),
                            plotly=(path3d_figure(result, title="single-circle"),),
                            summary={"final_position_error_m": np.linalg.norm(result.position_error[-1, 0])})
    rows = [
        {"experiment": "single-circle (Fig. 4) <i>", "equation": "(2.21)", "seed": "bounded", "ours": "ok",
         "check": "exit finished", "verdict": "holds", "section": "single-circle"},
        {"experiment": "J Hurwitz", "equation": "(2.33)", "seed": "Hurwitz", "ours": "max Re -1",
         "check": "roots match", "verdict": "fails"},
    ]
    html_file = write_report(tmp_path / "report.html", rows, [section])
    dom_text, stderr = chromium_dump(html_file, tmp_path)
    dom = assert_rendered_cleanly(dom_text, stderr, n_rows=2, n_plotly=1)
    cells = [td.all_text() for td in dom.find_id("report-rows").find_all("td")]
    assert "single-circle (Fig. 4) <i>" in cells and "J Hurwitz" in cells and "(2.33)" in cells
    assert dom.find_id("single-circle").find_all("img")[0].attrs["src"].startswith("data:image/png;base64,")
