"""The command line mounts each kind's sub-app from its ``cli`` module without importing the kind's numerics
(``registry.kind_app``): the same app object as ``KIND.app``, one help text, and a start-up that leaves the
heavy libraries unloaded until a command needs them."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

import uavgames.hinf as hinf
from uavgames.core.registry import KINDS, get_kind, kind_app
from uavgames.errors import ScenarioError

HEAVY = ["uavgames.formation.analysis", "uavgames.hinf.certificate", "uavgames.containment.analysis",
         "uavgames.reproduce", "uavgames.delay", "control", "scipy.signal", "cvxpy", "dask", "distributed",
         "matplotlib", "numba"]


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


def test_hinf_exports_load_on_first_use():
    assert set(hinf._WHERE) == set(hinf.__all__)
    for name in hinf.__all__:
        assert getattr(hinf, name) is getattr(__import__(hinf._WHERE[name], fromlist=[name]), name)
    assert set(hinf.__all__) <= set(dir(hinf))
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        hinf.nope  # noqa: B018
