"""MCAP pose timestamps past one second: ``foxglove.PoseInFrame`` stamps split integer nanoseconds into
``sec`` and ``nsec`` (``0 <= nsec < 1e9``).  Logs are read back with the ``mcap`` reader and
compared with stamps built from exact integers (``t = t0 + k h`` in whole nanoseconds), for the
quadrotor logs (:func:`~uavgames.io.mcaplog.write_mcap`) and the kinds' own logs
(:func:`~uavgames.io.kindlog.pose_message`, here through the pursuit log writer).
"""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
from mcap.reader import make_reader

from uavgames.io.kindlog import pose_message
from uavgames.io.mcaplog import write_mcap
from uavgames.models.layout import N_STATE, POS
from uavgames.sim.result import ExitReason, SimResult

T0_NS, H_NS, K = 750_000_000, 12_500_000, 240  # 0.75 s .. 3.7375 s in 12.5 ms steps: crosses 1, 2 and 3 s
NS = [T0_NS + k * H_NS for k in range(K)]


def _expected_stamp(ns: int) -> dict:
    return {"sec": ns // 10**9, "nsec": ns - (ns // 10**9) * 10**9}


def _poses(path):
    out = {}
    with open(path, "rb") as f:
        for _s, ch, msg in make_reader(f, validate_crcs=True).iter_messages(log_time_order=True):
            if ch.topic.endswith("/pose"):
                out.setdefault(ch.topic, []).append((msg.log_time, msg.publish_time, json.loads(msg.data)))
    return out


def _check_stamps(seen, positions):
    assert len(seen) == K
    secs = set()
    for k, (log_time, pub_time, pose) in enumerate(seen):
        ns = NS[k]
        assert log_time == ns and pub_time == ns
        st = pose["timestamp"]
        assert isinstance(st["sec"], int) and isinstance(st["nsec"], int)
        assert 0 <= st["nsec"] < 10**9
        assert st == _expected_stamp(ns)
        assert abs(st["sec"] + st["nsec"] * 1e-9 - ns * 1e-9) < 1e-12
        p = pose["pose"]["position"]
        np.testing.assert_allclose([p["x"], p["y"], p["z"]], positions[k], rtol=0, atol=1e-15)
        secs.add(st["sec"])
    assert secs == {0, 1, 2, 3}
    # spot values written out by hand
    k1 = (1_000_000_000 - T0_NS) // H_NS  # exactly t = 1 s
    assert seen[k1][2]["timestamp"] == {"sec": 1, "nsec": 0}
    assert seen[k1 + 1][2]["timestamp"] == {"sec": 1, "nsec": 12_500_000}
    assert seen[-1][2]["timestamp"] == {"sec": 3, "nsec": 737_500_000}


def test_quadrotor_log_pose_stamps_past_one_second(tmp_path):
    rng = np.random.default_rng(4)
    n = 2
    t = np.array(NS, dtype=float) / 1e9
    states = rng.normal(size=(K, n, N_STATE))
    res = SimResult(t=t, states=states, pos_ref=rng.normal(size=(K, n, 3)), vel_ref=rng.normal(size=(K, n, 3)),
                    force_des=rng.normal(size=(K, n, 3)), euler_des=rng.normal(scale=0.3, size=(K, n, 3)),
                    thrust=rng.uniform(5, 15, size=(K, n)), torque=rng.normal(scale=0.1, size=(K, n, 3)),
                    rotor_speed=rng.uniform(300, 600, size=(K, n, 4)), exit_reason=ExitReason.FINISHED,
                    message="reached t_final", dt=0.00125, control_dt=0.0125)
    poses = _poses(write_mcap(res, tmp_path / "late.mcap"))
    assert sorted(poses) == ["/uav0/pose", "/uav1/pose"]
    for j in range(n):
        _check_stamps(poses[f"/uav{j}/pose"], states[:, j, POS])


def test_pose_message_carries_seconds():
    assert pose_message(999_999_999, [0, 0, 0])["timestamp"] == {"sec": 0, "nsec": 999_999_999}
    assert pose_message(1_000_000_000, [0, 0, 0])["timestamp"] == {"sec": 1, "nsec": 0}
    assert pose_message(62_000_000_123, [1, 2, 3])["timestamp"] == {"sec": 62, "nsec": 123}


def test_kind_log_pose_stamps_past_one_second(tmp_path):
    """The pursuit log (a kind's own log, through kindlog.pose_message) read back at t >= 1 s."""
    from uavgames.pursuit.log import write_pursuit_mcap

    rng = np.random.default_rng(5)
    t = np.array(NS, dtype=float) / 1e9
    xi_p, xi_e = rng.normal(size=(K, 1, 3)), rng.normal(size=(K, 1, 3))
    game = SimpleNamespace(t=t, xi_p=xi_p, xi_e=xi_e, delta=xi_p - xi_e, v_p=rng.normal(size=(K, 1, 3)),
                           v_e=rng.normal(size=(K, 1, 3)))
    result = SimpleNamespace(game=game, config=SimpleNamespace(name="late-game", kind="pursuit"),
                             exit_reason=ExitReason.FINISHED, message="done", metrics={"x": 1.0})
    poses = _poses(write_pursuit_mcap(result, tmp_path))
    _check_stamps(poses["/pursuer/pose"], xi_p[:, 0])
    _check_stamps(poses["/evader/pose"], xi_e[:, 0])
