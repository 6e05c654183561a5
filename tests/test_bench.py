"""uavgames bench: the JSON shape of the issue and figures that are measured, not asserted (no timings are
checked, only that they are positive and that the two engines agree)."""

import json

import pytest
from typer.testing import CliRunner

from uavgames import bench
from uavgames.cli import app


def test_bench_json_shape_and_agreement(monkeypatch):
    monkeypatch.setattr(bench, "T_FAST", 0.04)
    monkeypatch.setattr(bench, "formation_tick", lambda: bench._tick(20, 40))
    monkeypatch.setattr(bench, "crazyflow_rates", lambda agents: None)  # the optional extra: not part of the test
    res = CliRunner().invoke(app, ["bench", "--agents", "1", "3", "--repeat", "1", "--no-memory", "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert set(out) >= {"machine", "sim", "formation_tick", "crazyflow", "memory"}
    assert [r["agents"] for r in out["sim"]] == [1, 3]
    for r in out["sim"]:
        assert r["agent_steps_per_s"] > 0 and r["reference_agent_steps_per_s"] > 0
        assert r["max_abs_diff"] <= 1e-12  # the fast path equals the reference on the same inputs
    ft = out["formation_tick"]
    assert ft["agents"] == 20 and 0 < ft["p50_ms"] <= ft["p99_ms"]
    assert out["machine"]["numba_threads"] >= 1
    assert out["crazyflow"] == [] and out["crazyflow_installed"] is False


def test_memory_probe_counts_stored_samples():
    rows = bench.memory_per_agent(agents=(200,), seconds=0.2, samples=("all", "none"))
    stored, none = rows
    assert stored["samples"] == "all" and none["samples"] == "none"
    # 101 stored samples x 256 bytes per agent is ~26 kB; metrics only keeps a few hundred bytes per agent
    assert stored["bytes_per_agent"] > 10_000 > none["bytes_per_agent"]


@pytest.mark.parametrize("args", [["--agents", "0"], ["--agents", "1", "x"]])
def test_bench_bad_input_is_a_named_error(args):
    res = CliRunner().invoke(app, ["bench", *args, "--json"])
    assert res.exit_code == 2
    assert json.loads(res.stdout)["error"] == "ScenarioError"
