"""Compiled fast path (uavgames.sim.fast) against the numpy reference simulate()."""

import numpy as np
import pytest

from uavgames.control.attitude import AttitudePID
from uavgames.control.backstepping import BacksteppingGains
from uavgames.control.trajectory import SeedPath
from uavgames.errors import UnsupportedError
from uavgames.models.layout import POS, VEL
from uavgames.models.quadrotor import QuadrotorParams
from uavgames.sim.fast import simulate_fast, simulate_law_fast
from uavgames.sim.quadsim import OffsetReference, SimConfig, simulate
from uavgames.sim.result import ExitReason

P = QuadrotorParams()
G = BacksteppingGains()
PID = AttitudePID()
#: arrays of SimResult compared with the states
_ARRAYS = ("t", "pos_ref", "vel_ref", "force_des", "euler_des", "thrust", "torque", "rotor_speed")


def _setup(n: int, seed: int):
    """n agents on a circle (ramp from 0 s, circle from 1 s) with random offsets and perturbed initial states."""
    rng = np.random.default_rng(seed)
    offsets = rng.normal(scale=1.0, size=(n, 3)) * [1.0, 1.0, 0.1]
    x0 = np.zeros((n, 12))
    x0[:, POS] = offsets + [0.0, 0.0, 1.0] + rng.normal(scale=0.05, size=(n, 3))
    x0[:, VEL] = rng.normal(scale=0.05, size=(n, 3))
    x0[:, 6:9] = rng.normal(scale=0.02, size=(n, 3))
    x0[:, 9:12] = rng.normal(scale=0.05, size=(n, 3))
    ref = OffsetReference(SeedPath(shape="circle", ramp_start=0.0, track_start=1.0), offsets)
    return ref, x0


@pytest.mark.parametrize("dt", [0.002, 0.001])
@pytest.mark.parametrize("n", [1, 50])
def test_fast_equals_reference(n, dt):
    ref, x0 = _setup(n, seed=n)
    cfg = SimConfig(t_final=4.0, dt=dt, control_dt=0.002, stop_on="all")
    want = simulate(P, G, PID, ref, x0, cfg)
    got = simulate_fast(P, G, PID, ref, x0, cfg)
    assert want.exit_reason is ExitReason.FINISHED and got.exit_reason is ExitReason.FINISHED
    assert got.states.shape == want.states.shape == (cfg.n_control + 1, n, 12)
    assert np.all(np.isfinite(got.states))
    assert np.max(np.abs(got.states - want.states)) <= 1e-12
    for name in _ARRAYS:  # commands: 1e-12 relative to their size (rotor speeds are ~1e3 rad/s)
        a, b = getattr(got, name), getattr(want, name)
        assert a.shape == b.shape, name
        assert np.max(np.abs(a - b)) <= 1e-12 * max(1.0, float(np.max(np.abs(b)))), name
    assert np.array_equal(got.agent_exit, want.agent_exit)
    assert np.array_equal(got.agent_t_end, want.agent_t_end)
    assert got.dt == want.dt and got.control_dt == want.control_dt


def test_fast_stop_on_any_agrees_without_failures():
    ref, x0 = _setup(3, seed=7)
    cfg = SimConfig(t_final=0.2, stop_on="any")
    got = simulate_fast(P, G, PID, ref, x0, cfg)
    assert np.max(np.abs(got.states - simulate(P, G, PID, ref, x0, cfg).states)) <= 1e-12


def test_fast_falls_back_to_reference_when_an_agent_fails():
    ref, x0 = _setup(4, seed=3)
    x0[2, VEL] = [2e3, 0.0, 0.0]  # beyond velocity_bound: agent 2 diverges at the first step
    cfg = SimConfig(t_final=0.2, stop_on="all")
    want = simulate(P, G, PID, ref, x0, cfg)
    got = simulate_fast(P, G, PID, ref, x0, cfg)
    assert got.exit_reason is want.exit_reason is ExitReason.DIVERGED
    assert np.array_equal(got.agent_exit, want.agent_exit)
    assert got.message == want.message
    np.testing.assert_array_equal(got.states, want.states)


def test_unsupported_config_raises():
    ref, x0 = _setup(2, seed=1)
    with pytest.raises(UnsupportedError, match="fast path"):
        simulate_fast(P, G, PID, ref, x0, SimConfig(t_final=0.2, integrator="euler"))


def test_ideal_inner_loop_equals_reference():
    """Assumption 1 literally (inner_loop="ideal"): attitude = command, thrust = mu_d, on both engines."""
    ref, x0 = _setup(6, seed=5)
    cfg = SimConfig(t_final=3.0, inner_loop="ideal", stop_on="all")
    want = simulate(P, G, PID, ref, x0, cfg)
    got = simulate_fast(P, G, PID, ref, x0, cfg)
    assert want.exit_reason is ExitReason.FINISHED and got.exit_reason is ExitReason.FINISHED
    assert np.max(np.abs(got.states - want.states)) <= 1e-12
    for name in _ARRAYS:
        a, b = getattr(got, name), getattr(want, name)
        assert np.max(np.abs(a - b)) <= 1e-12 * max(1.0, float(np.max(np.abs(b)))), name
    assert np.all(got.states[:, :, 9:12] == 0.0) and np.all(got.torque == 0.0)


def test_unsupported_reference_and_options_raise():
    ref, x0 = _setup(2, seed=1)
    cfg = SimConfig(t_final=0.2)

    def plain(t):  # a Reference without sample(times)
        return ref(t)

    with pytest.raises(UnsupportedError, match="OffsetReference"):
        simulate_fast(P, G, PID, plain, x0, cfg)

    class Law:  # a ForceLaw other than the formation law
        def start(self, times, batch): ...

        def __call__(self, k, t, x): ...

    with pytest.raises(UnsupportedError, match=r"formation law, not Law"):
        simulate_law_fast(P, PID, Law(), x0, cfg)
    with pytest.raises(UnsupportedError, match=r"sample\(times\)"):
        simulate_fast(P, G, PID, Law(), x0, cfg)


def test_fast_samples_other_references_per_agent():
    """A reference with sample(times) other than an OffsetReference is sampled per agent (M = N columns)."""
    ref, x0 = _setup(5, seed=11)

    class Sampled:
        def sample(self, times):
            return ref.sample(times)

    cfg = SimConfig(t_final=0.4, stop_on="all")
    want = simulate(P, G, PID, ref, x0, cfg)
    got = simulate_fast(P, G, PID, Sampled(), x0, cfg)
    assert got.exit_reason is ExitReason.FINISHED
    assert np.max(np.abs(got.states - want.states)) <= 1e-12
    np.testing.assert_array_equal(got.pos_ref, want.pos_ref)
    np.testing.assert_array_equal(got.vel_ref, want.vel_ref)
