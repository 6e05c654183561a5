"""The `uavgames` command: JSON contract, outputs, errors."""

import json
import subprocess
import sys

from typer.testing import CliRunner

from uavgames.cli import app
from uavgames.io.mcaplog import read_mcap_summary

runner = CliRunner()


def test_run_json_prints_one_object_and_writes_outputs(tmp_path):
    # a real subprocess, as a user runs it: stdout must be exactly one JSON object
    proc = subprocess.run(
        [sys.executable, "-m", "uavgames.cli", "run", "single-circle", "--json", "--out", str(tmp_path),
         "--set", "sim.t_final=12"],
        capture_output=True, text=True, check=True,
    )
    out = json.loads(proc.stdout)
    assert set(out) >= {"scenario", "exit_reason", "metrics", "outputs"}
    assert out["scenario"] == "single-circle" and out["exit_reason"] == "finished"
    for key in ("rms_position_error_m", "max_position_error_m", "final_position_error_m", "hover_thrust_N"):
        assert isinstance(out["metrics"][key], float)
    mcap = [p for p in out["outputs"] if p.endswith(".mcap")]
    pngs = [p for p in out["outputs"] if p.endswith(".png")]
    assert len(mcap) == 1 and len(pngs) == 4
    counts = read_mcap_summary(mcap[0])
    assert counts["/uav0/pose"] == 6001 and counts["/run/summary"] == 1
    summary = json.loads((tmp_path / "single-circle-summary.json").read_text())
    assert summary["metrics"] == out["metrics"]


def test_run_bad_override_is_named_error_json():
    res = runner.invoke(app, ["run", "single-circle", "--json", "--set", "sim.dt=.nan"])
    assert res.exit_code == 2
    err = json.loads(res.stdout)
    assert err["error"] == "ScenarioError" and "sim.dt" in err["message"]


def test_scenarios_lists_builtins():
    res = runner.invoke(app, ["scenarios"])
    assert res.exit_code == 0
    assert "single-circle" in res.stdout and "single-figure8" in res.stdout


def test_reproduce_json_rows():
    res = runner.invoke(app, ["reproduce", "--only", "error-matrix", "--only", "hover", "--json"])
    assert res.exit_code == 0, res.stdout
    rows = json.loads(res.stdout)["rows"]
    assert [r["verdict"] for r in rows] == ["holds", "holds"]
    assert set(rows[0]) == {"experiment", "seed", "ours", "check", "verdict"}


def test_reproduce_unknown_experiment():
    res = runner.invoke(app, ["reproduce", "--only", "nope", "--json"])
    assert res.exit_code == 2
    assert "unknown experiment" in json.loads(res.stdout)["message"]


def test_analyze_seed_form_and_physical_links():
    res = runner.invoke(app, ["analyze", "formation-directed-delay", "--json"])
    assert res.exit_code == 0, res.stdout
    seed = json.loads(res.stdout)
    for key in ("hurwitz", "max_real_eig", "sup_rho", "beta", "beta_max_delay_independent", "delay_independent",
                "delay_margin_s", "rightmost_roots", "lmi", "model"):
        assert key in seed
    assert seed["hurwitz"] and not seed["delay_independent"] and seed["sup_rho"] > 1
    assert 1.0 < seed["delay_margin_s"] < 1.2 and seed["stable_at_tau"] is False
    assert seed["lmi"]["feasible"] is False and seed["lmi"]["status"] == "infeasible"
    res = runner.invoke(app, ["analyze", "formation-directed-delay", "--model", "physical", "--json"])
    phys = json.loads(res.stdout)
    assert phys["delay_independent"] and phys["delay_margin_s"] is None
    assert phys["theorem3_certifies"] and phys["sup_rho"] < 1  # the same frequency test, on the link model
    res = runner.invoke(app, ["analyze", "single-circle", "--json"])
    assert res.exit_code == 2 and "formation" in json.loads(res.stdout)["message"]
