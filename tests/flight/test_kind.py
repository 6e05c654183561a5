"""Kind ``flight``: a formation scenario flown through ``uavgames run``, its reproduce row, bad input."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from flight_checks import check_nominal
from uavgames.cli import app
from uavgames.core.registry import run_builtin
from uavgames.core.verdict import HOLDS
from uavgames.flight.rows import ROWS
from uavgames.io.mcaplog import iter_recovered

runner = CliRunner()
#: [m], followers' rms formation error on the row's 20 s path at 10 % loss (more of the circle than the 14 s
#: path of test_flight.py: follower 3 measured 0.53 m alone on 2 cores, 0.56 m beside another test)
ROW_RMS_BOUND = 0.8


@pytest.mark.cpu_exclusive  # a real-time flight: alone on the machine (tests/conftest.py)
def test_the_reproduce_row_flies_at_ten_percent_loss():
    row = ROWS["flight-loss-10"]()
    assert row.verdict is HOLDS, row.ours
    assert "4 vehicles" in row.ours and "0 failsafe events" in row.ours
    flight = run_builtin(row.scenario)  # the row's own flight (cached): the course of every nominal flight
    assert flight.config.flight.loss == 0.1
    out = flight.report.to_dict()
    check_nominal(out, ROW_RMS_BOUND)
    for v in out["vehicles"]:
        link = v["link"]
        assert link["counters_final"], link  # the vehicle's counters after its last set point
        lost = link["setpoints_lost"] / link["setpoints_sent"]
        assert 0.05 < lost < 0.15, link  # the relay's Bernoulli 10 %
        assert link["relay_command"]["down"]["dropped"] > 0


@pytest.mark.cpu_exclusive
def test_run_writes_the_log_report_and_summary(tmp_path):
    res = runner.invoke(app, ["run", "fly-formation-directed-loss10", "--json", "--out", str(tmp_path),
                              "--set", "set=[sim.t_final=12]", "--set", "flight.loss=0",
                              "--set", "flight.time_scale=2"])
    assert res.exit_code == 0, res.stdout
    out = json.loads(res.stdout)
    assert out["kind"] == "flight" and out["exit_reason"] == "landed" and out["metrics"]["all_idle"] is True
    assert out["metrics"]["max_setpoints_lost_fraction"] == 0.0
    names = sorted(p.rsplit("/", 1)[1] for p in out["outputs"])
    assert names == ["fly-formation-directed-loss10-flight.json", "fly-formation-directed-loss10-flight.mcap",
                     "fly-formation-directed-loss10-summary.json"]
    report = json.loads((tmp_path / "fly-formation-directed-loss10-flight.json").read_text())
    assert [v["final_state"] for v in report["vehicles"]] == ["IDLE"] * 4
    topics = {ch.topic for _, ch, _ in iter_recovered(tmp_path / "fly-formation-directed-loss10-flight.mcap")}
    assert {"/leader/pose", "/fsm/transition", "/run/summary"} <= topics


@pytest.mark.parametrize("sets, words", [
    (["formation=single-circle"], ["kind 'single'", "formation"]),
    (["formation=no-such-scenario"], ["no-such-scenario"]),
    (["flight.loss=1.5"], ["--loss must be in [0, 1)"]),
    (["flight.time_scale=100"], ["--time-scale"]),
    (["flight.connect=[127.0.0.1:5000]", "flight.loss=0"], ["--mocap-port"]),
    (["flight.connect=[127.0.0.1:5000]"], ["with --connect the links and the motion capture are real"]),
    (["flight.gcs=nonsense"], ["udpout:HOST:PORT"]),
    (["set=[sim.t_final=-1]"], ["t_final"]),
])
def test_bad_flight_scenarios_are_named_errors(tmp_path, sets, words):
    args = ["run", "fly-formation-directed-loss10", "--json", "--out", str(tmp_path / "o")]
    for s in sets:
        args += ["--set", s]
    res = runner.invoke(app, args)
    assert res.exit_code == 2, res.stdout
    out = json.loads(res.stdout)
    assert out["error"] != "InternalError" and "Traceback" not in res.stdout
    for w in words:
        assert w in out["message"], out["message"]
    assert not (tmp_path / "o").exists()
