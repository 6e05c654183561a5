"""Tests of uavgames.report.html (the self-contained report.html) and its plotly path figure.

The browser test renders a real report in headless Chromium (Debian package
``chromium``; ``.ci/run`` installs it) and reads the dumped DOM: it fails, not
skips, when Chromium is missing.
"""

from __future__ import annotations

import base64
from pathlib import Path

import numpy as np
import pytest
from matplotlib.figure import Figure

from uavgames.core.registry import load_scenario, run
from uavgames.models.layout import N_STATE, POS
from uavgames.report.html import VERDICTS, ReportSection, render_report, write_report
from uavgames.report.plotly_paths import path3d_figure
from uavgames.sim.result import ExitReason, SimResult

from .browser import Node, assert_rendered_cleanly, chromium_dump, parse

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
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


def test_report_renders_in_headless_chromium(tmp_path):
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
