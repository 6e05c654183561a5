"""The command line mounts each kind's sub-app from its ``cli`` module without importing the kind's numerics
(``registry.kind_app``): the same app object as ``KIND.app``, one help text, and a start-up that leaves the
heavy libraries unloaded until a command needs them."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

import uavgames.delay as delay
import uavgames.hinf as hinf
import uavgames.pursuit as pursuit
from uavgames.core.registry import KINDS, builtin_dir, get_kind, kind_app, kind_schema
from uavgames.errors import ScenarioError

HEAVY = ["uavgames.formation.analysis", "uavgames.hinf.certificate", "uavgames.containment.analysis",
         "uavgames.reproduce", "uavgames.delay", "control", "scipy.signal", "cvxpy", "dask", "distributed",
         "matplotlib", "numba", "uavgames.pursuit.game", "scipy.special"]


@pytest.mark.parametrize("name", list(KINDS))
def test_kind_app_is_the_kinds_own_app(name):
    kind = get_kind(name)
    assert kind_app(name) is kind.app
    if kind.app is not None:
        assert kind.help == kind.app.info.help and kind.help


def test_the_kinds_with_a_sub_app():
    assert {n for n in KINDS if kind_app(n) is not None} == {"formation", "hinf", "containment"}
    with pytest.raises(ScenarioError, match="unknown scenario kind 'nope'"):
        kind_app("nope")


def test_the_command_line_starts_without_the_numerics():
    code = ("import json, sys, uavgames.cli as c; "
            f"print(json.dumps({{h: h in sys.modules for h in {HEAVY!r}}}), "
            "sorted(g.name for g in c.app.registered_groups))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    loaded, groups = res.stdout.rsplit("} ", 1)
    assert not any(json.loads(loaded + "}").values()), loaded
    assert groups.strip() == str(["containment", "formation", "hinf"])


def test_a_sub_app_command_still_runs_its_numerics(tmp_path):
    res = subprocess.run([sys.executable, "-m", "uavgames.cli", "hinf", "gamma-star", "f16-lateral", "--json"],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    assert out["plant"] == "f16-lateral" and out["gamma"] > 0


@pytest.mark.parametrize("package", [hinf, delay, pursuit], ids=lambda p: p.__name__)
def test_package_exports_load_on_first_use(package):
    assert set(package._WHERE) == set(package.__all__)
    for name in package.__all__:
        assert getattr(package, name) is getattr(__import__(package._WHERE[name], fromlist=[name]), name)
    assert set(package.__all__) <= set(dir(package))
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        package.nope  # noqa: B018


@pytest.mark.parametrize("name", list(KINDS))
def test_kind_schema_is_the_kinds_own_schema(name):
    assert kind_schema(name) is get_kind(name).schema
    with pytest.raises(ScenarioError, match="unknown scenario kind 'nope'"):
        kind_schema("nope")


def _one_builtin_per_kind() -> dict[str, str]:
    import yaml

    out: dict[str, str] = {}
    for path in sorted(builtin_dir().glob("*.yaml")):
        out.setdefault(yaml.safe_load(path.read_text()).get("kind", "single"), path.stem)
    return out


def test_validating_a_scenario_imports_only_its_schema():
    """``load_scenario`` (the first step of ``uavgames fly`` and of every command) reads the kind's schema
    module, not its runner, rows or figures, nor any heavy library the schema does not use.  (Pursuit and
    containment scenarios are checked with their numerics when validated: Theorem 2's conditions, the GAREs.)"""
    names = _one_builtin_per_kind()
    assert set(names) == set(KINDS)
    names = {k: v for k, v in names.items() if k not in ("pursuit", "containment")}
    unwanted = [m for m in HEAVY if m != "uavgames.delay"] + \
        [KINDS[k].rsplit(".", 1)[0] + part for k in KINDS for part in (".run", ".rows", ".kind")]
    code = ("import json, sys; from uavgames.core.registry import load_scenario; "
            f"[load_scenario(n) for n in {list(names.values())!r}]; "
            f"print(json.dumps([m for m in {unwanted!r} if m in sys.modules]))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert json.loads(res.stdout) == []
