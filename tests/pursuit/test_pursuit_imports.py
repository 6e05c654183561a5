"""The pursuit game core imports no chapter package; the kind layer beside it imports no chapter-2 package.

The game core (``__init__``, ``game``, ``value``, ``capture``, ``kinematic``) may use only
``uavgames.errors``, ``uavgames.core.arrays``, ``uavgames.core.lazy`` (the package's lazy exports) and
``uavgames.sim.integrate`` besides itself: checked
statically (its import statements) and dynamically (what ``import uavgames.pursuit`` loads in a fresh
interpreter).  Every module of the package (the scenario kind included) is checked for chapter-2 and
chapter-4 imports.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import uavgames.pursuit

CORE = ("__init__", "game", "value", "capture", "kinematic")
ALLOWED = ("uavgames", "uavgames.errors", "uavgames.core", "uavgames.core.arrays", "uavgames.core.lazy", "uavgames.sim",
           "uavgames.sim.integrate")
FORBIDDEN = ("uavgames.formation", "uavgames.single", "uavgames.control", "uavgames.models", "uavgames.delay",
             "uavgames.graphs", "uavgames.hinf", "uavgames.sim.quadsim", "uavgames.sim.laws")
PACKAGE_DIR = Path(uavgames.pursuit.__file__).resolve().parent


def _allowed(name: str) -> bool:
    return name in ALLOWED or name == "uavgames.pursuit" or name.startswith("uavgames.pursuit.")


def _imports(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    names: list[str] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            assert node.level == 0, f"{path.name}: relative import"
            names.append(node.module or "")
        elif isinstance(node, ast.Import):
            names.extend(alias.name for alias in node.names)
    return [n for n in names if n.startswith("uavgames")]


def test_game_core_imports_stay_inside_the_allowed_modules():
    for stem in CORE:
        for name in _imports(PACKAGE_DIR / f"{stem}.py"):
            assert _allowed(name), f"{stem}.py imports {name}"


def test_no_module_of_the_package_imports_a_chapter_2_or_4_package():
    for path in sorted(PACKAGE_DIR.glob("*.py")):
        for name in _imports(path):
            assert not any(name == f or name.startswith(f + ".") for f in FORBIDDEN), f"{path.name} imports {name}"


def test_fresh_interpreter_loads_only_the_game_core():
    # every lazy export resolved, so that each module behind the package's names is loaded and checked
    code = ("import sys, json, uavgames.pursuit as p; [getattr(p, n) for n in p.__all__]; "
            "print(json.dumps(sorted(m for m in sys.modules if m.startswith('uavgames'))))")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout
    loaded = json.loads(out)
    assert {"uavgames.pursuit.game", "uavgames.pursuit.value", "uavgames.pursuit.kinematic"} <= set(loaded), loaded
    assert all(_allowed(m) for m in loaded), loaded
