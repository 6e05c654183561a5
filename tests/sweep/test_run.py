"""Sweeps on a Dask cluster (one shared LocalCluster): complete tables, reruns that skip, run_many, the CLI."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from sweep.fakekind import fake_source
from uavgames.cli import app
from uavgames.sweep import run as run_mod
from uavgames.sweep.run import run_sweep
from uavgames.sweep.spec import build_spec

runner = CliRunner()


def test_grid_and_samples_fill_the_table(tmp_path, fake_kinds, client):
    spec = build_spec(fake_source(tmp_path), ["x=0.5,1.5", "n=1,2,3"], samples=2, seed=3)
    seen = []
    out = run_sweep(spec, tmp_path / "o", client=client, batch_size=2, progress=lambda f, w=None: seen.append(f))
    t = out.table
    assert (out.total, out.ran, out.skipped, out.tasks, len(t)) == (12, 12, 0, 6, 12)
    assert t.column("row_key").to_pylist() == [p.key for p in spec.points]
    assert t.column("x").to_pylist() == [0.5] * 6 + [1.5] * 6
    assert t.column("metrics.y").to_pylist() == [p.data["x"] ** 2 + p.data["n"] for p in spec.points]
    assert t.column("seed").to_pylist() == [p.seed for p in spec.points]
    assert set(t.column("exit_reason").to_pylist()) == {"done"}
    assert seen[-1] == 1.0 and seen == sorted(seen)
    assert len(list(out.table_path.glob("part-*.parquet"))) == 6


def test_rerun_skips_finished_rows(tmp_path, fake_kinds, client):
    spec = build_spec(fake_source(tmp_path), ["x=1,2,3,4"])
    first = run_sweep(spec, tmp_path / "o", client=client, batch_size=1)
    again = run_sweep(spec, tmp_path / "o", client=client)
    assert (again.resumed, again.ran, again.skipped, again.tasks, len(again.table)) == (True, 0, 4, 0, 4)
    lost = sorted(first.table_path.glob("part-*.parquet"))[0]  # as if that task had been in flight at a kill
    lost.unlink()
    third = run_sweep(spec, tmp_path / "o", client=client)
    assert (third.ran, third.skipped, len(third.table)) == (1, 3, 4)
    assert third.table.column("row_key").to_pylist() == [p.key for p in spec.points]


def test_tasks_use_run_many_on_the_workers(tmp_path, fake_kinds, client):
    spec = build_spec(fake_source(tmp_path, "fakebatch"), ["x=1,2,3,4,5,6"])
    t = run_sweep(spec, tmp_path / "o", client=client, batch_size=3).table
    assert t.column("batched").to_pylist() == [True] * 6
    assert t.column("metrics.batch_n").to_pylist() == [3.0] * 6
    plain = run_sweep(build_spec(fake_source(tmp_path), ["x=1,2"]), tmp_path / "p", client=client).table
    assert plain.column("batched").to_pylist() == [False] * 2


def test_error_rows_are_kept(tmp_path, fake_kinds, client):
    spec = build_spec(fake_source(tmp_path), ["fail=false,true"])
    out = run_sweep(spec, tmp_path / "o", client=client)
    assert out.error_rows == 1 and out.table.column("exit_reason").to_pylist() == ["done", "error"]


def _cli(*args):
    res = runner.invoke(app, ["sweep", *args])
    return res, res.stdout.strip().splitlines()


def test_cli_on_a_scheduler_json(tmp_path, cluster):
    res, lines = _cli("single-circle", "--grid", "initial.position=[0,0,1],[0.2,0,1]", "--grid",
                      "gains.K1=[2,2,3],[1,1,2]", "--set", "sim.t_final=0.2", "--scheduler", cluster.scheduler_address,
                      "--out", str(tmp_path / "o"), "--json")
    assert res.exit_code == 0, res.output
    assert len(lines) == 1  # one JSON object, no progress
    d = json.loads(lines[0])
    assert d["rows"] == {"total": 4, "skipped": 0, "ran": 4, "errors": 0, "in_table": 4}
    assert d["table"] == str(tmp_path / "o" / "table") and d["figures"] == []  # no numeric grid key
    assert set(d["timing"]) >= {"total_s", "run_s", "cluster_start_s"}
    res, lines = _cli("single-circle", "--grid", "initial.position=[0,0,1],[0.2,0,1]", "--grid",
                      "gains.K1=[2,2,3],[1,1,2]", "--set", "sim.t_final=0.2", "--scheduler", cluster.scheduler_address,
                      "--out", str(tmp_path / "o"), "--json")
    assert json.loads(lines[0])["rows"]["skipped"] == 4


def test_cli_figures_for_a_numeric_key(tmp_path, cluster):
    msg = _error(*_cli("single-circle", "--grid", "initial.position.0=0.0,0.1", "--out", str(tmp_path / "o"),
                       "--json"), "SweepError")
    assert "'position' is not a mapping" in msg  # a list is not indexed into: sweep the whole vector
    res, lines = _cli("single-circle", "--grid", "sim.t_final=0.1,0.2", "--scheduler", cluster.scheduler_address,
                      "--out", str(tmp_path / "o"), "--json", "--metric", "t_end_s")
    assert res.exit_code == 0, res.output
    d = json.loads(lines[0])
    assert d["figures"] == [str(tmp_path / "o" / "sweep-sim.t_final.png")]
    assert (tmp_path / "o" / "sweep-sim.t_final.png").stat().st_size > 1000


def _error(res, lines, name):
    assert res.exit_code == 2, res.output
    d = json.loads(lines[-1])
    assert d["error"] == name, d
    return d["message"]


def test_cli_bad_input_before_any_work(tmp_path, monkeypatch):
    out = tmp_path / "o"
    msg = _error(*_cli("single-circle", "--grid", "sim.t_finall=1,2", "--out", str(out), "--json"), "SweepError")
    assert "sim.t_finall" in msg and not out.exists()
    msg = _error(*_cli("single-circle", "--grid", "sim.dt=0.002,-1", "--out", str(out), "--json"), "SweepError")
    assert "sim.dt=-1" in msg and not out.exists()
    _error(*_cli("single-circle", "--samples", "0", "--out", str(out), "--json"), "SweepError")
    _error(*_cli("single-circle", "--samples", "3", "--out", str(out), "--json"), "NoSeedFieldError")
    _error(*_cli("single-circle", "--workers", "2", "--scheduler", "tcp://127.0.0.1:1", "--out", str(out), "--json"),
           "SweepError")
    f = tmp_path / "file"
    f.write_text("x")
    _error(*_cli("single-circle", "--grid", "sim.t_final=0.1", "--out", str(f), "--json"), "OutputError")
    monkeypatch.setattr(run_mod, "SCHEDULER_TIMEOUT_S", 1.0)
    msg = _error(*_cli("single-circle", "--grid", "sim.t_final=0.1", "--scheduler", "tcp://127.0.0.1:9",
                       "--out", str(out), "--json"), "SchedulerError")
    assert "tcp://127.0.0.1:9" in msg and "dask scheduler" in msg
    assert not (out / "table").exists()


def test_cli_other_sweep_in_out(tmp_path, cluster):
    args = ["single-circle", "--set", "sim.t_final=0.1", "--scheduler", cluster.scheduler_address, "--out",
            str(tmp_path / "o"), "--json"]
    assert _cli(*args, "--grid", "gains.K1=[2,2,3]")[0].exit_code == 0
    msg = _error(*_cli(*args, "--grid", "gains.K1=[1,1,2]"), "SweepMismatchError")
    assert "new --out" in msg


@pytest.mark.parametrize("quiet", [True, False])
def test_cli_text_output(tmp_path, cluster, quiet):
    res = runner.invoke(app, ["sweep", "single-circle", "--grid", "sim.t_final=0.1", "--scheduler",
                              cluster.scheduler_address, "--out", str(tmp_path / "o")] + (["--quiet"] if quiet else []))
    assert res.exit_code == 0, res.output
    assert "1/1 rows" in res.stdout
