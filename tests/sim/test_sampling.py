"""Sampling separate from stepping (SimConfig.sample_dt) and running metrics, in both engines: the metrics of
a decimated or sample-free run equal those computed from the full arrays."""

import dataclasses

import numpy as np
import pytest

from uavgames.control.attitude import AttitudePID
from uavgames.control.backstepping import BacksteppingGains
from uavgames.control.trajectory import SeedPath
from uavgames.core.registry import load_scenario
from uavgames.errors import RateError
from uavgames.models.quadrotor import QuadrotorParams
from uavgames.sim.fast import simulate_law_fast
from uavgames.sim.laws import OffsetReference, TrackingLaw
from uavgames.sim.metrics import formation_metrics, running_from_samples, tracking_metrics
from uavgames.sim.quadsim import SimConfig, simulate_law

P, G, PID = QuadrotorParams(), BacksteppingGains(), AttitudePID()
_FIELDS = ("sum_sq_err", "max_err", "last_err", "max_tilt", "window_thrust", "window_count", "err_at_mark", "count")


def _trackers(n=5, seed=0):
    rng = np.random.default_rng(seed)
    off = rng.normal(size=(n, 3)) * [1.0, 1.0, 0.1]
    x0 = np.zeros((n, 12))
    x0[:, :3] = off + [0, 0, 1] + rng.normal(scale=0.1, size=(n, 3))
    traj = SeedPath(shape="circle", ramp_start=0.0, track_start=1.0)
    return OffsetReference(traj, off), x0


def _metrics_close(a: dict, b: dict):
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_allclose(a[k], b[k], rtol=1e-12, atol=1e-15, err_msg=k)


@pytest.mark.parametrize("engine", ["fast", "reference"])
@pytest.mark.parametrize("sample_dt", [0.02, "none"])
def test_decimated_metrics_equal_full_array_metrics(engine, sample_dt):
    ref, x0 = _trackers()
    full = SimConfig(t_final=3.0, stop_on="all", hover_window=1.0, t_mark=2.5)
    sim = simulate_law_fast if engine == "fast" else simulate_law
    want = simulate_law(P, PID, TrackingLaw(ref, G, P), x0, full)
    got = sim(P, PID, TrackingLaw(ref, G, P), x0, dataclasses.replace(full, sample_dt=sample_dt))
    kw = dict(t_traj_end=2.5, weight=P.weight, hover_window=1.0)
    _metrics_close(tracking_metrics(got, **kw), tracking_metrics(want, **kw))
    assert "hover_thrust_N" in tracking_metrics(got, **kw) and "position_error_at_trajectory_end_m" in \
        tracking_metrics(got, **kw)
    every = got.sample_every
    if sample_dt == "none":
        assert every == 0 and got.t.size == 0 and got.states.shape == (0, 5, 12)
    else:
        assert every == 10 and got.t.size == 151
        np.testing.assert_allclose(got.t, want.t[::10], rtol=0, atol=1e-12)
        np.testing.assert_allclose(got.states, want.states[::10], rtol=0, atol=1e-12)
    assert got.t_last == pytest.approx(3.0)


def test_kernel_running_metrics_equal_the_arrays():
    """The kernel's running sums (every step) against the same sums from the stored arrays."""
    ref, x0 = _trackers(seed=3)
    cfg = SimConfig(t_final=2.0, stop_on="all", hover_window=0.5, t_mark=1.3)
    got = simulate_law_fast(P, PID, TrackingLaw(ref, G, P), x0, cfg)
    assert got.sample_every == 1 and got.running is not None
    want = running_from_samples(got, hover_window=0.5, t_mark=1.3)
    for f in _FIELDS:
        np.testing.assert_allclose(getattr(got.running, f), getattr(want, f), rtol=1e-12, atol=1e-15, err_msg=f)
    assert np.all(got.running.count == cfg.n_control + 1)


def test_formation_metrics_without_samples():
    moving = ["initial.follower_error=[[0.3, 0.0, 0.1], [0.0, -0.2, 0.0], [0.1, 0.1, 0.0]]"]
    scn = load_scenario("formation-directed-loss", moving + ["sim.t_final=2.0"])
    b = scn.to_domain()
    want = simulate_law(b.params, b.pid, b.law, b.x0, b.config)
    b2 = scn.to_domain()
    got = simulate_law_fast(b2.params, b2.pid, b2.law, b2.x0, dataclasses.replace(b2.config, sample_dt="none"))
    _metrics_close(formation_metrics(got), formation_metrics(want))
    assert formation_metrics(want)["worst_rms_formation_error_m"] > 0.05  # a formation that is not at rest


def test_sampling_is_checked():
    with pytest.raises(RateError, match="sample_dt"):
        SimConfig(t_final=1.0, sample_dt=0.003)  # not a multiple of control_dt
    with pytest.raises(RateError, match="divides t_final"):
        SimConfig(t_final=1.0, sample_dt=0.3)
    with pytest.raises(RateError, match="'none'"):
        SimConfig(t_final=1.0, sample_dt="some")
    assert SimConfig(t_final=1.0, sample_dt=0.1).n_samples == 11


def test_streamed_samples_are_decimated_in_both_engines():
    class Sink:
        def __init__(self):
            self.t = []

        def start(self, *a):
            pass

        def add(self, s):
            self.t.extend(np.asarray(s.t).tolist())

    ref, x0 = _trackers(n=2)
    cfg = SimConfig(t_final=1.0, sample_dt=0.1)
    for sim in (simulate_law, simulate_law_fast):
        sink = Sink()
        res = sim(P, PID, TrackingLaw(ref, G, P), x0, cfg, sink=sink)
        np.testing.assert_allclose(sink.t, res.t, atol=1e-12)
        np.testing.assert_allclose(res.t, np.arange(11) * 0.1, atol=1e-12)


@pytest.mark.parametrize("sample_dt", [None, 0.01])
def test_streamed_not_kept_samples_reach_the_sink_and_memory_stays_bounded(monkeypatch, sample_dt):
    """keep_samples=False: every sample goes to the sink through a small reused buffer; the result keeps none
    and reports the same metrics."""
    from uavgames.sim import fast

    monkeypatch.setattr(fast, "STREAM_ROWS", 37)  # a buffer much smaller than the run

    class Sink:
        def __init__(self):
            self.t, self.states = [], []

        def start(self, *a):
            pass

        def add(self, s):
            self.t.append(np.array(s.t))
            self.states.append(np.array(s.states))

    ref, x0 = _trackers(n=3)
    kept = SimConfig(t_final=1.0, sample_dt=sample_dt)
    want = simulate_law_fast(P, PID, TrackingLaw(ref, G, P), x0, kept)
    sink = Sink()
    got = simulate_law_fast(P, PID, TrackingLaw(ref, G, P), x0, dataclasses.replace(kept, keep_samples=False),
                            sink=sink)
    assert got.t.size == 0 and got.sample_every == 0 and got.t_last == pytest.approx(1.0)
    np.testing.assert_array_equal(np.concatenate(sink.t), want.t)
    np.testing.assert_array_equal(np.concatenate(sink.states), want.states)
    assert max(len(b) for b in sink.t) <= 37
    _metrics_close(tracking_metrics(got), tracking_metrics(want))
    ref_run = simulate_law(P, PID, TrackingLaw(ref, G, P), x0, dataclasses.replace(kept, keep_samples=False))
    assert ref_run.t.size == 0
    _metrics_close(tracking_metrics(ref_run), tracking_metrics(want))


def test_a_decimated_run_that_ends_early_has_no_hover_thrust_in_either_engine(monkeypatch):
    from uavgames.sim import fast
    from uavgames.sim.guard import StopFlag

    monkeypatch.setattr(fast, "CHUNK_SECONDS", 1e-6)  # small chunks: the flag is seen before the end

    ref, x0 = _trackers(n=2)
    cfg = SimConfig(t_final=1.0, sample_dt=0.1, hover_window=0.5)

    class StopAt:  # a stop flag set from the 20th check on
        def __init__(self):
            self.calls, self.flag = 0, StopFlag()

        def is_set(self):
            self.calls += 1
            if self.calls >= 5:
                self.flag.set("test")
            return self.flag.is_set()

        @property
        def reason(self):
            return self.flag.reason

    for sim in (simulate_law, simulate_law_fast):
        res = sim(P, PID, TrackingLaw(ref, G, P), x0, cfg, stop=StopAt())
        assert res.t_last < 1.0
        assert "hover_thrust_N" not in tracking_metrics(res, hover_window=0.5)
