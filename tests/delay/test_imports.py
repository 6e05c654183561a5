"""uavgames.delay is a generic toolkit: it imports no chapter package (formation, graphs, ...).

Checked twice: statically (every import statement of src/uavgames/delay/*.py)
and dynamically (what ``import uavgames.delay`` loads in a fresh interpreter;
``uavgames/__init__.py`` itself imports only ``uavgames.errors``, so anything
else in ``sys.modules`` was pulled in by the toolkit).
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

import uavgames.delay

FORBIDDEN = (
    "uavgames.formation",
    "uavgames.graphs",
    "uavgames.control",
    "uavgames.models",
    "uavgames.sim",
    "uavgames.hinf",
    "uavgames.analysis",
    "uavgames.io",
    "uavgames.report",
    "uavgames.pipeline",
)
#: The only uavgames modules the toolkit may use (besides itself).
ALLOWED = ("uavgames", "uavgames.delay", "uavgames.errors", "uavgames.linalg", "uavgames.core", "uavgames.constants")

PACKAGE_DIR = Path(uavgames.delay.__file__).resolve().parent
SOURCES = sorted(PACKAGE_DIR.glob("*.py"))


def _under(name: str, prefixes: tuple[str, ...]) -> bool:
    return any(name == p or name.startswith(p + ".") for p in prefixes)


def _imported_modules(path: Path) -> list[str]:
    """Absolute names of every module an import statement in ``path`` names (relative ones resolved)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    names: list[str] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.extend(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = "uavgames.delay".split(".")
                base = base[: len(base) - (node.level - 1)] if node.level > 1 else base
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            names.append(mod)
            names.extend(f"{mod}.{a.name}" for a in node.names)  # "from uavgames import graphs"
    return names


def test_the_package_has_sources():
    assert {p.name for p in SOURCES} >= {"__init__.py", "_common.py", "roots.py", "frequency.py", "margin.py",
                                         "lmi.py", "simulate.py"}


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: p.name)
def test_no_chapter_imports_statically(path):
    names = _imported_modules(path)
    bad = [n for n in names if _under(n, FORBIDDEN)]
    assert not bad, f"{path.name} imports {bad}"
    # ``from uavgames.delay import x`` names uavgames.delay.x, ``from uavgames import errors`` uavgames.errors
    other = [n for n in names if _under(n, ("uavgames",)) and not _under(n, ALLOWED)]
    assert not other, f"{path.name} imports uavgames modules outside {ALLOWED}: {other}"


def test_no_chapter_imports_dynamically():
    code = (
        "import json, sys\n"
        "import uavgames\n"
        "base = sorted(m for m in sys.modules if m.startswith('uavgames'))\n"
        "import uavgames.delay\n"
        "[getattr(uavgames.delay, n) for n in uavgames.delay.__all__]  # every lazy export's module loaded\n"
        "print(json.dumps({'base': base, 'all': sorted(m for m in sys.modules if m.startswith('uavgames'))}))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    mods = json.loads(out.stdout.strip().splitlines()[-1])
    # the check is meaningful only if importing uavgames alone loads no chapter package
    assert not [m for m in mods["base"] if _under(m, FORBIDDEN)], mods["base"]
    assert {"uavgames.delay", "uavgames.delay.margin", "uavgames.delay.lmi"} <= set(mods["all"])
    bad = [m for m in mods["all"] if _under(m, FORBIDDEN)]
    assert not bad, f"import uavgames.delay loads {bad}"
    other = [m for m in mods["all"] if not _under(m, ALLOWED)]
    assert not other, f"import uavgames.delay loads uavgames modules outside {ALLOWED}: {other}"
