"""Batched simulator: rates, batched vs per-agent reference, exit reasons."""

import numpy as np
import pytest

from uavgames.control.attitude import AttitudePID
from uavgames.control.backstepping import BacksteppingGains
from uavgames.control.trajectory import Hover, SeedPath, Takeoff
from uavgames.errors import RateError, ShapeError, SingularAttitudeError
from uavgames.models.layout import EULER, N_STATE, OMEGA, POS, VEL
from uavgames.models.quadrotor import QuadrotorParams
from uavgames.sim.quadsim import OffsetReference, SimConfig, simulate, simulate_per_agent
from uavgames.sim.result import ExitReason

P = QuadrotorParams()
G = BacksteppingGains()
PID = AttitudePID()


def test_control_period_must_be_multiple_of_step():
    with pytest.raises(RateError, match="whole multiple"):
        SimConfig(dt=0.003, control_dt=0.002)
    with pytest.raises(RateError, match="whole multiple"):
        SimConfig(dt=0.0015, control_dt=0.002)
    cfg = SimConfig(dt=0.0005, control_dt=0.002, t_final=1.0)
    assert cfg.substeps == 4 and cfg.n_control == 500
    with pytest.raises(RateError, match="t_final"):
        SimConfig(t_final=1.0011, control_dt=0.002, dt=0.001)
    with pytest.raises(RateError, match="positive"):
        SimConfig(dt=-1.0)


def _agents(n, rng):
    x0 = np.zeros((n, N_STATE))
    x0[:, POS] = rng.normal(scale=0.1, size=(n, 3)) + [0, 0, 1.0]
    x0[:, VEL] = rng.normal(scale=0.1, size=(n, 3))
    x0[:, EULER] = rng.normal(scale=0.05, size=(n, 3))
    x0[:, OMEGA] = rng.normal(scale=0.05, size=(n, 3))
    offsets = rng.normal(scale=0.5, size=(n, 3)) * [1.0, 1.0, 0.1]  # large steps would saturate f_zd
    return x0, offsets


@pytest.mark.parametrize("inner_loop", ["pid", "ideal"])
def test_batched_equals_per_agent_reference(inner_loop):
    rng = np.random.default_rng(42)
    x0, offsets = _agents(4, rng)
    # slow ramp: a fast one (2 m/s velocity step) kicks the D term through eta_d' (seed-notes)
    traj = SeedPath(shape="figure8", ramp_start=0.2, track_start=2.2)
    ref = OffsetReference(traj, offsets)
    cfg = SimConfig(t_final=3.0, dt=0.001, control_dt=0.002, inner_loop=inner_loop)
    a = simulate(P, G, PID, ref, x0, cfg)
    b = simulate_per_agent(P, G, PID, ref, x0, cfg)
    assert a.exit_reason is b.exit_reason is ExitReason.FINISHED
    assert a.states.shape == (1501, 4, N_STATE)
    for name in ("states", "pos_ref", "force_des", "euler_des", "thrust", "torque", "rotor_speed"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=0, atol=1e-12, err_msg=name)
    # agents really move differently (the comparison is not trivially equal)
    assert np.ptp(a.states[-1, :, 0]) > 0.5


def test_x0_shape_checked():
    ref = OffsetReference(Hover(), np.zeros((1, 3)))
    with pytest.raises(ShapeError):
        simulate(P, G, PID, ref, np.zeros((1, 11)))


def test_sampled_data_instability_ends_as_diverged_without_warnings():
    """J (2.33) is Hurwitz for any positive gains, but with F_d held over a 0.1 s
    period, K1 = K2 = 20 on x/y is unstable: the run must stop as 'diverged'.
    (pytest turns RuntimeWarnings, e.g. overflow, into errors in this suite.)"""
    x0 = np.zeros((1, N_STATE))
    x0[0, 0], x0[0, 2] = 0.01, 1.0
    gains = BacksteppingGains(K1=(20, 20, 3), K2=(20, 20, 3))
    cfg = SimConfig(t_final=20.0, dt=0.1, control_dt=0.1, inner_loop="ideal", position_bound=10.0)
    res = simulate(P, gains, PID, OffsetReference(Hover(), np.zeros((1, 3))), x0, cfg)
    assert res.exit_reason is ExitReason.DIVERGED
    assert "left the bounded region" in res.message
    assert res.t[-1] < 2.0
    x = np.abs(res.states[:, 0, 0])
    assert np.all(np.diff(x[1:]) > 0)  # growing, not a glitch
    for name in ("states", "thrust", "torque", "force_des", "euler_des"):
        assert np.all(np.isfinite(getattr(res, name))), name
    # the same gains at the seed's 500 Hz are fine
    ok = simulate(P, gains, PID, OffsetReference(Hover(), np.zeros((1, 3))), x0,
                  SimConfig(t_final=5.0, inner_loop="ideal"))
    assert ok.exit_reason is ExitReason.FINISHED


def test_downward_force_mid_run_ends_as_singular_attitude():
    x0 = np.zeros((1, N_STATE))
    x0[0, 2] = 1.0
    ref = OffsetReference(Takeoff(z0=1.0, z1=-50.0, duration=0.5, t0=1.0), np.zeros((1, 3)))
    res = simulate(P, G, PID, ref, x0, SimConfig(t_final=5.0))
    assert res.exit_reason is ExitReason.SINGULAR_ATTITUDE
    assert "f_zd <= 0" in res.message
    assert 1.0 <= res.t[-1] < 1.5
    assert np.all(np.isfinite(res.thrust))


def test_infeasible_force_at_start_raises():
    x0 = np.zeros((1, N_STATE))
    x0[0, 2] = 10.0
    ref = OffsetReference(Hover((0, 0, 0.0)), np.zeros((1, 3)))
    with pytest.raises(SingularAttitudeError, match="f_zd"):
        simulate(P, G, PID, ref, x0, SimConfig(t_final=1.0))


def test_progress_reaches_one():
    seen = []
    ref = OffsetReference(Hover(), np.zeros((1, 3)))
    x0 = np.zeros((1, N_STATE))
    x0[0, 2] = 1.0
    simulate(P, G, PID, ref, x0, SimConfig(t_final=0.5), progress=seen.append)
    assert seen[-1] == 1.0 and all(0 <= s <= 1 for s in seen) and len(seen) > 10


def _step_batch(steps):
    x0 = np.zeros((len(steps), N_STATE))
    x0[:, 2] = 1.0
    x0[:, 0] = -np.asarray(steps)
    return x0, OffsetReference(Hover(), np.zeros((len(steps), 3)))


def test_stop_on_all_keeps_independent_agents_running():
    """Monte-Carlo mode: agents that fail are frozen, the others finish, and the
    survivors' trajectories equal what they do alone."""
    steps = [0.5, 3.0, 1.0]  # a 3 m set-point step ends with f_zd <= 0 (seed-notes N13)
    x0, ref = _step_batch(steps)
    cfg = SimConfig(t_final=4.0, stop_on="all")
    res = simulate(P, G, PID, ref, x0, cfg)
    assert list(res.agent_exit) == ["finished", "singular-attitude", "finished"]
    assert res.exit_reason is ExitReason.SINGULAR_ATTITUDE and "1 of 3 agent(s)" in res.message
    assert res.t[-1] == pytest.approx(4.0)
    assert res.agent_t_end[1] < 0.5 and res.agent_t_end[0] == pytest.approx(4.0)
    frozen = res.t > res.agent_t_end[1] + 1e-9
    assert np.all(res.states[frozen, 1] == res.states[frozen][0, 1])
    alone, _ = _step_batch([1.0])
    solo = simulate(P, G, PID, OffsetReference(Hover(), np.zeros((1, 3))), alone, SimConfig(t_final=4.0))
    np.testing.assert_allclose(res.states[:, 2], solo.states[:, 0], atol=1e-12)
    for name in ("states", "thrust", "torque", "rotor_speed", "euler_des"):
        assert np.all(np.isfinite(getattr(res, name))), name
    # default: one failing agent stops the whole system; the others are marked 'stopped'
    res_any = simulate(P, G, PID, ref, x0, SimConfig(t_final=4.0))
    assert list(res_any.agent_exit) == ["stopped", "singular-attitude", "stopped"]
    assert res_any.t[-1] < 0.5


def test_stop_on_all_per_agent_divergence():
    x0 = np.zeros((2, N_STATE))
    x0[:, 2] = 1.0
    x0[1, 0] = 0.01
    gains = BacksteppingGains(K1=(20, 20, 3), K2=(20, 20, 3))
    cfg = SimConfig(t_final=3.0, dt=0.1, control_dt=0.1, inner_loop="ideal", position_bound=10.0, stop_on="all")
    res = simulate(P, gains, PID, OffsetReference(Hover(), np.zeros((2, 3))), x0, cfg)
    assert list(res.agent_exit) == ["finished", "diverged"]
    assert res.t[-1] == pytest.approx(3.0)
    for name in ("states", "thrust", "torque", "force_des", "euler_des"):
        assert np.all(np.isfinite(getattr(res, name))), name
    from uavgames.sim.metrics import tracking_metrics

    assert all(np.isfinite(v) for v in tracking_metrics(res).values())
