"""uavgames.pursuit imports no chapter-2 package: only errors, core.arrays and sim.integrate besides itself.

Checked statically (every import statement of src/uavgames/pursuit/*.py) and dynamically (what
``import uavgames.pursuit`` loads in a fresh interpreter).
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import uavgames.pursuit

ALLOWED = ("uavgames", "uavgames.errors", "uavgames.core", "uavgames.core.arrays", "uavgames.sim",
           "uavgames.sim.integrate")
PACKAGE_DIR = Path(uavgames.pursuit.__file__).resolve().parent


def _allowed(name: str) -> bool:
    return name in ALLOWED or name == "uavgames.pursuit" or name.startswith("uavgames.pursuit.")


def test_static_imports_stay_inside_the_allowed_modules():
    for path in sorted(PACKAGE_DIR.glob("*.py")):
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("uavgames"):
                assert node.level == 0 and _allowed(node.module), f"{path.name} imports {node.module}"
            elif isinstance(node, ast.Import):
                for alias in node.names:
                    assert not alias.name.startswith("uavgames") or _allowed(alias.name), f"{path.name}: {alias.name}"


def test_fresh_interpreter_loads_no_chapter_package():
    code = "import sys, json, uavgames.pursuit; print(json.dumps(sorted(m for m in sys.modules if m.startswith('uavgames'))))"
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout
    loaded = json.loads(out)
    assert all(_allowed(m) for m in loaded), loaded
