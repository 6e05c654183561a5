"""Adding a kind is one package and one registry line: a toy kind plugged in by that line alone
is run by `uavgames run`, writes its summary, and its rows appear in `uavgames reproduce`."""

import json

import pytest
from typer.testing import CliRunner

from uavgames.cli import app
from uavgames.core import registry
from uavgames.core.jsonio import loads_strict
from uavgames.errors import ScenarioError
from uavgames.reproduce import experiments

runner = CliRunner()


@pytest.fixture
def toy_line(monkeypatch):
    monkeypatch.setitem(registry.KINDS, "toy", "toy_kind")  # tests/ is on pytest's pythonpath
    yield


def test_a_new_kind_is_one_registry_line(toy_line, tmp_path):
    scn = tmp_path / "decay.yaml"
    scn.write_text("name: decay\nkind: toy\nrate: 0.5\n")
    res = runner.invoke(app, ["run", str(scn), "--out", str(tmp_path / "out"), "--json"])
    assert res.exit_code == 0, res.stdout
    out = loads_strict(res.stdout)
    assert out["kind"] == "toy" and out["exit_reason"] == "decayed"
    assert out["metrics"]["final_x"] == pytest.approx(0.36787944117144233)
    summary = json.loads((tmp_path / "out" / "decay-summary.json").read_text())
    assert summary["scenario_config"] == {"name": "decay", "description": "", "seed_figure": "", "kind": "toy",
                                          "rate": 0.5, "t_final": 2.0}
    assert list(experiments())[-1] == "toy-decay"
    res = runner.invoke(app, ["reproduce", "--only", "toy-decay", "--json"])
    assert loads_strict(res.stdout)["rows"][0]["verdict"] == "holds"


def test_unknown_kind_is_a_named_error(tmp_path):
    scn = tmp_path / "x.yaml"
    scn.write_text("name: x\nkind: pursuit-someday\n")
    with pytest.raises(ScenarioError, match="unknown kind 'pursuit-someday'; choose one of single, formation, hinf, pursuit"):
        registry.load_scenario(scn)


def test_registry_lines_name_their_kind():
    assert [k.name for k in registry.all_kinds()] == list(registry.KINDS)
    for k in registry.all_kinds():
        assert k.schema.model_fields["kind"].annotation.__args__ == (k.name,)
