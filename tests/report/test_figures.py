"""Tests of uavgames.report.figures."""

from __future__ import annotations

import numpy as np

from uavgames.models.layout import EULER, N_STATE, POS
from uavgames.report.figures import tracking_figures
from uavgames.sim.result import ExitReason, SimResult

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def make_result(k: int = 50, n: int = 2, seed: int = 0) -> SimResult:
    rng = np.random.default_rng(seed)
    dt = 0.02
    t = np.arange(k) * dt
    states = rng.normal(scale=0.05, size=(k, n, N_STATE))
    pos_ref = np.empty((k, n, 3))
    for j in range(n):
        pos_ref[:, j] = np.stack([np.cos(t + j), np.sin(t + j), 0.5 * t + j], axis=-1)
    states[:, :, POS] += pos_ref
    euler_des = rng.normal(scale=0.1, size=(k, n, 3))
    states[:, :, EULER] += euler_des
    return SimResult(
        t=t,
        states=states,
        pos_ref=pos_ref,
        vel_ref=rng.normal(size=(k, n, 3)),
        force_des=rng.normal(size=(k, n, 3)),
        euler_des=euler_des,
        thrust=rng.uniform(5, 15, size=(k, n)),
        torque=rng.normal(scale=0.1, size=(k, n, 3)),
        rotor_speed=rng.uniform(300, 600, size=(k, n, 4)),
        exit_reason=ExitReason.FINISHED,
        message="",
        dt=dt / 10,
        control_dt=dt,
    )


def test_tracking_figures_written(tmp_path):
    out_dir = tmp_path / "figs"
    paths = tracking_figures(make_result(), out_dir, prefix="demo_", title="Synthetic")
    names = [p.name for p in paths]
    assert names == ["demo_path3d.png", "demo_position.png", "demo_attitude.png", "demo_controls.png"]
    for p in paths:
        assert p.parent == out_dir and p.is_file()
        data = p.read_bytes()
        assert data[:8] == PNG_SIGNATURE
        assert len(data) > 10_000


def test_tracking_figures_nonfinite_and_single_agent(tmp_path):
    res = make_result(k=20, n=1)
    res.states[10:, 0, :] = np.nan
    paths = tracking_figures(res, tmp_path)
    assert [p.name for p in paths] == ["path3d.png", "position.png", "attitude.png", "controls.png"]
    assert all(p.read_bytes()[:8] == PNG_SIGNATURE for p in paths)
