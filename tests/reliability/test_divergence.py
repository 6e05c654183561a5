"""A run that diverges is a result, not a crash: exit reason `diverged`, strict JSON, files written."""

from typer.testing import CliRunner

from uavgames.cli import app
from uavgames.core.jsonio import loads_strict

runner = CliRunner()


def test_overflow_from_a_finite_state_is_a_diverged_run(tmp_path):
    # was: AttributeError: 'NoneType' object has no attribute 'value'
    res = runner.invoke(app, ["run", "formation-directed", "--set", "graph.adjacency=[[0,0,0],[1e300,0,0],[0,1,0]]",
                              "--set", "sim.t_final=2", "--out", str(tmp_path), "--json"])
    assert res.exit_code == 0, res.stdout
    out = loads_strict(res.stdout)  # no Infinity / NaN anywhere
    assert out["exit_reason"] == "diverged" and "not finite" in out["message"]
    assert (tmp_path / "formation-directed-summary.json").is_file()
    loads_strict((tmp_path / "formation-directed-summary.json").read_text())


def test_a_vehicle_that_flips_ends_early_with_strict_json(tmp_path):
    res = runner.invoke(app, ["run", "single-circle", "--set", "initial.rates=[300, 0, 0]", "--set", "sim.t_final=2",
                              "--out", str(tmp_path), "--json"])
    assert res.exit_code == 0, res.stdout
    out = loads_strict(res.stdout)
    assert out["exit_reason"] == "singular-attitude" and out["metrics"]["n_finished"] == 0, out
    assert out["metrics"]["t_end_s"] < 0.1
