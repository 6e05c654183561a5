"""``uavgames reproduce --out DIR`` writes a self-contained report.html that renders in headless
Chromium: the table of rows, the backing run's PNGs and its interactive 3-D paths, no JS error."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from uavgames.cli import app
from uavgames.core.jsonio import loads_strict

from .browser import assert_rendered_cleanly, chromium_dump

runner = CliRunner()


def test_reproduce_out_writes_a_report_that_renders(tmp_path):
    res = runner.invoke(app, ["reproduce", "--only", "single-circle", "--only", "theorem2", "--out", str(tmp_path),
                              "--json"])
    assert res.exit_code == 0, res.stdout
    out = loads_strict(res.stdout)
    report = tmp_path / "report.html"
    assert out["report"] == str(report) and report.is_file()
    assert [r["verdict"] for r in out["rows"]] == ["holds", "holds"]
    # the backing run's files are written beside the report, and the report carries them inlined
    assert (tmp_path / "single-circle" / "single-circle.mcap").is_file()
    summary = json.loads((tmp_path / "single-circle" / "single-circle-summary.json").read_text())
    assert summary["exit_reason"] == "finished"
    html = report.read_text()
    assert html.count('<img src="data:image/png;base64,') == 4  # path3d, position, attitude, controls

    dom_text, stderr = chromium_dump(report, tmp_path)
    dom = assert_rendered_cleanly(dom_text, stderr, n_rows=2, n_plotly=1)
    section = dom.find_id("single-circle")
    assert section is not None and section.find_all("img")
    cells = [td.all_text() for td in dom.find_id("report-rows").find_all("td")]
    assert any("Theorem 2" in c for c in cells) and any("single-circle (Fig. 10)" in c for c in cells)
    assert summary["metrics"]["rms_position_error_m"] > 0
    assert f"{summary['metrics']['rms_position_error_m']}" in section.all_text()  # the run's summary is shown
