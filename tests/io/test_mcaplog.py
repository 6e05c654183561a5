"""Tests of uavgames.io.mcaplog (MCAP logs of SimResult)."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from mcap.reader import make_reader

from uavgames.io.mcaplog import read_mcap_summary, write_mcap
from uavgames.models.layout import EULER, N_STATE, POS, VEL
from uavgames.models.rotations import euler_to_quat
from uavgames.sim.result import ExitReason, SimResult


def make_result(k: int = 50, n: int = 2, seed: int = 0) -> SimResult:
    rng = np.random.default_rng(seed)
    dt = 0.01
    return SimResult(
        t=np.arange(k) * dt,
        states=rng.normal(size=(k, n, N_STATE)),
        pos_ref=rng.normal(size=(k, n, 3)),
        vel_ref=rng.normal(size=(k, n, 3)),
        force_des=rng.normal(size=(k, n, 3)),
        euler_des=rng.normal(scale=0.3, size=(k, n, 3)),
        thrust=rng.uniform(5, 15, size=(k, n)),
        torque=rng.normal(scale=0.1, size=(k, n, 3)),
        rotor_speed=rng.uniform(300, 600, size=(k, n, 4)),
        exit_reason=ExitReason.FINISHED,
        message="reached t_final",
        dt=dt / 10,
        control_dt=dt,
    )


METRICS = {"rms_position_error_m": 0.25, "n_steps": 50}


TOPICS = ("pose", "attitude", "command", "error")


def test_topics_counts_and_schemas(tmp_path):
    res = make_result()
    out = write_mcap(res, tmp_path / "sub" / "run.mcap", scenario="demo", metrics=METRICS)
    assert out == tmp_path / "sub" / "run.mcap" and out.is_file()

    counts = read_mcap_summary(out)
    expected = {f"/uav{j}/{s}": 50 for j in range(2) for s in TOPICS}
    expected["/run/summary"] = 1
    assert counts == expected

    with open(out, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        assert {s.encoding for s in summary.schemas.values()} == {"jsonschema"}
        assert {c.message_encoding for c in summary.channels.values()} == {"json"}
        for s in summary.schemas.values():
            assert json.loads(s.data)["type"] == "object"
        pose_schema = {summary.channels[c].topic: summary.schemas[summary.channels[c].schema_id].name for c in summary.channels}
        assert pose_schema["/uav1/pose"] == "foxglove.PoseInFrame"
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        assert meta["uavgames"]["scenario"] == "demo"
        assert meta["uavgames"]["n_agents"] == "2"


def test_messages_decode_to_state(tmp_path):
    res = make_result()
    out = write_mcap(res, tmp_path / "run.mcap", metrics=METRICS)
    t_ns = np.rint(res.t * 1e9).astype(np.int64)
    seen = {}
    last_time = -1
    with open(out, "rb") as f:
        for _schema, channel, msg in make_reader(f).iter_messages(log_time_order=False):
            assert msg.log_time >= last_time  # written in time order
            last_time = msg.log_time
            assert msg.publish_time == msg.log_time
            data = json.loads(msg.data)
            seen.setdefault(channel.topic, []).append((msg.log_time, data))

    i, j = 17, 1
    log_time, pose = seen[f"/uav{j}/pose"][i]
    assert log_time == t_ns[i]
    assert pose["frame_id"] == "world"
    assert pose["timestamp"]["sec"] * 10**9 + pose["timestamp"]["nsec"] == t_ns[i]
    p = pose["pose"]["position"]
    np.testing.assert_allclose([p["x"], p["y"], p["z"]], res.states[i, j, POS])
    o = pose["pose"]["orientation"]
    q = np.array([o["w"], o["x"], o["y"], o["z"]])
    np.testing.assert_allclose(np.linalg.norm(q), 1.0, atol=1e-12)
    np.testing.assert_allclose(q, euler_to_quat(res.states[i, j, EULER]), atol=1e-15)

    _, att = seen[f"/uav{j}/attitude"][i]
    assert att["timestamp_s"] == pytest.approx(res.t[i])
    np.testing.assert_allclose([att["phi"], att["theta"], att["psi"]], res.states[i, j, EULER])
    np.testing.assert_allclose([att["phi_des"], att["theta_des"], att["psi_des"]], res.euler_des[i, j])

    _, cmd = seen[f"/uav{j}/command"][i]
    assert cmd["thrust_N"] == pytest.approx(res.thrust[i, j])
    np.testing.assert_allclose(cmd["torque_N_m"], res.torque[i, j])
    np.testing.assert_allclose(cmd["rotor_speed_rad_s"], res.rotor_speed[i, j])
    np.testing.assert_allclose(cmd["force_des_N"], res.force_des[i, j])

    _, err = seen[f"/uav{j}/error"][i]
    e = res.pos_ref[i, j] - res.states[i, j, POS]
    np.testing.assert_allclose(err["position_error_m"], e)
    assert err["position_error_norm_m"] == pytest.approx(np.linalg.norm(e))
    np.testing.assert_allclose(err["velocity_error_m_s"], res.vel_ref[i, j] - res.states[i, j, VEL])

    ((t_sum, summary),) = seen["/run/summary"]
    assert t_sum == t_ns[-1]
    assert summary["exit_reason"] == "finished"
    assert summary["message"] == "reached t_final"
    assert summary["metrics"] == {"rms_position_error_m": 0.25, "n_steps": 50.0}


def test_agent_names_and_nonfinite(tmp_path):
    res = make_result(k=10)
    res.states[5, 0, 0] = np.nan
    res.torque[6, 1, 2] = np.inf
    res = dataclasses.replace(res, exit_reason=ExitReason.DIVERGED)
    out = write_mcap(res, tmp_path / "div.mcap", agent_names=["alpha", "beta"], metrics={"cost": float("inf")})
    counts = read_mcap_summary(out)
    assert set(counts) == {f"/{a}/{s}" for a in ("alpha", "beta") for s in TOPICS} | {"/run/summary"}
    with open(out, "rb") as f:
        msgs = {}
        for _s, ch, m in make_reader(f).iter_messages():
            msgs.setdefault(ch.topic, []).append(json.loads(m.data))  # strict JSON, no NaN
    assert msgs["/alpha/pose"][5]["pose"]["position"]["x"] is None
    assert msgs["/beta/command"][6]["torque_N_m"][2] is None
    assert msgs["/run/summary"][0]["metrics"] == {"cost": None}
    assert msgs["/run/summary"][0]["exit_reason"] == "diverged"


def test_invalid_inputs(tmp_path):
    res = make_result(k=5)
    with pytest.raises(ValueError):
        write_mcap(res, tmp_path / "a.mcap", agent_names=["only_one"])
    with pytest.raises(ValueError):
        write_mcap(res, tmp_path / "a.mcap", agent_names=["a/b", "c"])
    res = dataclasses.replace(res, thrust=res.thrust[:, :1])
    with pytest.raises(ValueError):
        write_mcap(res, tmp_path / "a.mcap")
    assert not (tmp_path / "a.mcap").exists()


def test_large_log_is_complete(tmp_path):
    """4 agents x 5000 samples: every message arrives (timing lives in benchmarks/)."""
    res = make_result(k=5000, n=4, seed=3)
    out = write_mcap(res, tmp_path / "big.mcap")
    counts = read_mcap_summary(out)
    assert sum(counts.values()) == 4 * 4 * 5000 + 1
