"""Headless-Chromium helpers for the report tests: dump a page's DOM after its scripts ran,
parse it, and check that it rendered cleanly (no JS error, table rows, plotly figures drawn)."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import pytest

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
