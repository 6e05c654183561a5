"""Kind ``pursuit`` end to end: `uavgames run` on the built-in games, its log and figures,
bad scenarios as named errors before any compute."""

from __future__ import annotations

import json

import numpy as np
import pytest
from mcap.reader import make_reader
from scipy.integrate import solve_ivp
from typer.testing import CliRunner

from uavgames.cli import app
from uavgames.core.jsonio import loads_strict
from uavgames.core.registry import load_scenario, run
from uavgames.pursuit.kinematic import GameExit
from uavgames.pursuit.run import flee_policy

runner = CliRunner()


def _run_json(args):
    res = runner.invoke(app, [*args, "--json"])
    assert res.exit_code in (0, 2), res.stdout
    return res.exit_code, loads_strict(res.stdout)


def test_pe_5_4_run_metrics_log_and_figures(tmp_path):
    code, out = _run_json(["run", "pe-5-4", "--out", str(tmp_path)])
    assert code == 0 and out["kind"] == "pursuit" and out["exit_reason"] == "captured"
    m = out["metrics"]
    assert m["captured"] is True and 0 < m["capture_time_s"] <= m["capture_time_bound_s"]
    assert m["min_distance_m"] == pytest.approx(0.25, abs=1e-9)  # the event is located on the capture sphere
    assert m["max_speed_pursuer_m_s"] <= 5.0 and m["max_speed_evader_m_s"] <= 4.0
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert pngs == ["pe-5-4-distance.png", "pe-5-4-positions.png", "pe-5-4-velocities.png"]
    with open(tmp_path / "pe-5-4.mcap", "rb") as f:
        msgs = {}
        for _s, ch, msg in make_reader(f).iter_messages():
            msgs.setdefault(ch.topic, []).append(json.loads(msg.data))
    r = run(load_scenario("pe-5-4"))
    k = r.game.t.size
    assert {t: len(v) for t, v in msgs.items()} == {"/pursuer/pose": k, "/evader/pose": k, "/game/state": k,
                                                    "/run/summary": 1}
    last = msgs["/game/state"][-1]
    assert last["distance_m"] == pytest.approx(np.linalg.norm(r.game.delta[-1, 0]), rel=1e-12)
    pos = msgs["/evader/pose"][-1]["pose"]["position"]
    np.testing.assert_allclose([pos["x"], pos["y"], pos["z"]], r.game.xi_e[-1, 0], rtol=1e-12)
    assert msgs["/run/summary"][0]["exit_reason"] == "captured"


def test_capture_time_agrees_with_an_independent_integration():
    """The run's capture time against solve_ivp of delta' = v_p*(delta) - v_e*(delta) with a terminal event."""
    r = run(load_scenario("pe-5-4", ["sim.dt=0.001"]))
    b = r.config.to_domain()
    def f(_t, d):
        v_p, v_e = r.value.velocities(d[None])
        return (v_p - v_e)[0]

    def hit(_t, d):
        return np.linalg.norm(d) - b.capture_radius

    hit.terminal, hit.direction = True, -1
    sol = solve_ivp(f, (0.0, 20.0), b.xi_p0 - b.xi_e0, events=hit, rtol=1e-12, atol=1e-12, method="DOP853")
    assert r.metrics["capture_time_s"] == pytest.approx(sol.t_events[0][0], rel=1e-6)


def test_fleeing_evader_is_not_captured_and_settles_at_the_predicted_offset():
    r = run(load_scenario("pe-5-4-suboptimal"))
    assert r.exit_reason is GameExit.TIME_LIMIT and r.metrics["captured"] is False
    assert r.metrics["capture_time_s"] is None and r.metrics["capture_time_bound_s"] is None
    b = r.config.to_domain()
    v_e = flee_policy(b.xi_p0, b.xi_e0, b.game.lam_e)(np.zeros((1, 3)))[0]
    assert np.max(np.abs(v_e)) == pytest.approx(4.0) and np.all(np.abs(r.game.v_e[:, 0] - v_e) < 1e-12)
    # at the end the pursuer matches the evader's velocity, axis by axis
    np.testing.assert_allclose(r.game.v_p[-1, 0], v_e, atol=1e-6)


@pytest.mark.parametrize("overrides, match", [
    (["game.lambda_p=4", "game.lambda_e=4"], "lambda_p"),
    (["game.lambda_p=3"], "lambda_p"),
    (["game.R_p=[0.1, -0.1, 0.1]"], "game.R_p"),
    (["game.Q=[3, 0, 3]"], "game.Q"),
    (["players.evader.position=[0.1, 0.0, 0.0]"], "capture"),
    (["players.pursuer.position=[.nan, 0, 0]"], "players.pursuer.position"),
    (["game.dynamics=quadrotor"], "game.dynamics"),
    (["game.evader=bogus"], "game.evader"),
    (["sim.dt=5"], "fewer than 10 steps"),
])
def test_bad_games_are_named_errors(overrides, match):
    args = ["run", "pe-5-4"]
    for o in overrides:
        args += ["--set", o]
    code, out = _run_json(args)
    assert code == 2 and out["error"] == "ScenarioError" and match in out["message"], out


def test_rigid_body_players_track_and_capture(tmp_path):
    code, out = _run_json(["run", "pe-5-4-rigid", "--out", str(tmp_path)])
    assert code == 0 and out["exit_reason"] == "captured", out
    m = out["metrics"]
    assert m["capture_time_bound_s"] is None  # Lemma 3 is about kinematic players
    kin = run(load_scenario("pe-5-4")).metrics["capture_time_s"]
    assert kin < m["capture_time_s"] < 2 * kin  # dynamics lag the kinematic game, but not without bound
    assert m["final_velocity_error_m_s"] < 0.1 and m["max_attitude_error_rad"] < 1e-3
    r = run(load_scenario("pe-5-4-rigid"))
    # the logged positions are the rigid bodies' own
    with open(tmp_path / "pe-5-4-rigid.mcap", "rb") as f:
        poses = [json.loads(msg.data) for _s, ch, msg in make_reader(f).iter_messages() if ch.topic == "/pursuer/pose"]
    p = poses[-1]["pose"]["position"]
    np.testing.assert_allclose([p["x"], p["y"], p["z"]], r.game.xi_p[-1, 0], rtol=1e-12)


def test_irl_run_learns_the_critic_and_captures(tmp_path):
    code, out = _run_json(["run", "pe-5-4-irl", "--out", str(tmp_path)])
    assert code == 0 and out["exit_reason"] == "captured", out
    m = out["metrics"]
    assert m["captured"] is True and m["critic_grad_rel_error"] <= 0.02 and m["irl_games"] >= 2
    assert m["min_distance_m"] <= 0.25 + 1e-12 and m["capture_time_bound_s"] is None
    assert (tmp_path / "pe-5-4-irl-critic_weights.png").is_file()


@pytest.mark.parametrize("overrides, match", [
    (["game.policy=irl", "game.dynamics=rigid_body"], "needs game.dynamics: kinematic"),
    (["game.policy=irl", "game.evader=flee"], "needs game.dynamics: kinematic and game.evader: nash"),
    (["game.irl.alpha=10"], "game.irl has no effect with game.policy: exact"),
    (["game.policy=irl", "game.irl.T=-1"], "game.irl.T"),
])
def test_bad_irl_settings(overrides, match):
    args = ["run", "pe-5-4"]
    for o in overrides:
        args += ["--set", o]
    code, out = _run_json(args)
    assert code == 2 and out["error"] == "ScenarioError" and match in out["message"], out
