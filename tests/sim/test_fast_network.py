"""The compiled network kernel (uavgames.sim.network via uavgames.sim.fast) against the numpy reference:
formations with delays and seeded loss, batches of formations, streaming, progress and the stop flag."""

import dataclasses

import numpy as np
import pytest

from uavgames.core.registry import load_scenario
from uavgames.sim import fast
from uavgames.sim.fast import simulate_fast, simulate_law_fast, simulate_many_fast
from uavgames.sim.guard import StopFlag
from uavgames.sim.quadsim import SimConfig, simulate_law
from uavgames.sim.result import ExitReason

_ARRAYS = ("t", "states", "pos_ref", "vel_ref", "force_des", "euler_des", "thrust", "torque", "rotor_speed")

#: formation variants: (built-in scenario, overrides); every link model of the kernel appears once.  Each one
#: moves: the followers start off their slots and the leader ramps onto its circle from t = 0, so the links'
#: delays, losses and the leader's acceleration all reach the forces within the 2 s run
MOVING = ["initial.follower_error=[[0.3, 0.0, 0.1], [0.0, -0.2, 0.0], [0.1, 0.1, 0.0]]", "leader.ramp_start=0.0",
          "leader.track_start=4.0"]
CASES = {
    "delay-constant": ("formation-directed-delay", MOVING),
    "loss-bernoulli": ("formation-directed-loss", MOVING),
    "gilbert-elliott-100Hz": ("formation-directed", MOVING + ["links.loss.kind=gilbert-elliott", "links.loss.p_gb=0.2",
                                                              "links.loss.p_bg=0.5", "links.loss.loss_good=0.1",
                                                              "links.loss.loss_bad=0.8", "links.packet_period=0.01",
                                                              "links.delay.tau=0.013", "links.seed=5"]),
    "sinusoid": ("formation-directed", MOVING + ["links.delay.kind=sinusoid", "links.delay.tau=0.1",
                                                 "links.delay.amplitude=0.05", "links.delay.period=0.7",
                                                 "links.seed=2"]),
    "per-link-pinned-accel": ("formation-undirected", MOVING + ["links.delay.kind=per-link",
                                                                "links.leader_accel=pinned"]),
}


def _built(name, overrides, t_final=2.0):
    scn = load_scenario(name, overrides + [f"sim.t_final={t_final}"])
    if scn.links.delay.kind == "per-link":
        n = len(scn.graph.pinning)
        rng = np.random.default_rng(1)
        per = rng.uniform(0.0, 0.2, (n, n)).round(3).tolist()
        scn = load_scenario(name, overrides + [f"sim.t_final={t_final}", f"links.delay.per_link={per}",
                                               f"links.delay.leader={rng.uniform(0, 0.2, n).round(3).tolist()}"])
    return scn, scn.to_domain()


def _close(got, want, tol=1e-12):
    for name in _ARRAYS:
        a, b = getattr(got, name), getattr(want, name)
        assert a.shape == b.shape, name
        assert np.all(np.isfinite(a)), name
        assert np.max(np.abs(a - b)) <= tol * max(1.0, float(np.max(np.abs(b)))), name


@pytest.mark.parametrize("case", list(CASES))
def test_formation_fast_equals_reference(case):
    name, overrides = CASES[case]
    scn, b = _built(name, overrides)
    want = simulate_law(b.params, b.pid, b.law, b.x0, b.config)
    b2 = scn.to_domain()  # a fresh law: the same seeded losses and delay phases
    got = simulate_law_fast(b2.params, b2.pid, b2.law, b2.x0, b2.config)
    assert want.exit_reason is ExitReason.FINISHED and got.exit_reason is ExitReason.FINISHED
    assert np.ptp(want.force_des[:, 1:], axis=0).max() > 0.1  # the followers' forces move: the case is not at rest
    _close(got, want)
    assert got.message == want.message
    np.testing.assert_array_equal(got.agent_exit, want.agent_exit)


def test_losses_and_delays_matter():
    """The kernel does not ignore the links: loss and delay each change the followers' forces."""
    err = ["initial.follower_error=[[0.3, 0, 0], [0, -0.2, 0.1], [0.1, 0.1, 0]]"]
    scn, b = _built("formation-directed", err)
    base = simulate_law_fast(b.params, b.pid, b.law, b.x0, b.config)
    for over in (["links.delay.tau=0.1"], ["links.loss.kind=bernoulli", "links.loss.p=0.5"]):
        _, bb = _built("formation-directed", err + over)
        other = simulate_law_fast(bb.params, bb.pid, bb.law, bb.x0, bb.config)
        assert np.max(np.abs(other.force_des[:, 1:] - base.force_des[:, 1:])) > 1e-6
        np.testing.assert_allclose(other.force_des[:, 0], base.force_des[:, 0], atol=1e-9)  # the leader's own


def test_many_formations_in_one_kernel_equal_each_run_alone():
    seeds, taus = [0, 1, 2, 3], [0.0, 0.05, 0.1, 0.2]
    scns = [load_scenario("formation-directed-loss", MOVING + [f"links.seed={s}", f"links.delay.tau={t}",
                                                               "sim.t_final=1.0"]) for s, t in zip(seeds, taus)]
    builts = [s.to_domain() for s in scns]
    got = simulate_many_fast(builts[0].params, builts[0].pid, [b.law for b in builts], [b.x0 for b in builts],
                             builts[0].config)
    for scn, res in zip(scns, got):
        b = scn.to_domain()
        _close(res, simulate_law(b.params, b.pid, b.law, b.x0, b.config))
    assert np.max(np.abs(got[0].states - got[3].states)) > 1e-3  # their delays and losses differ, and it shows


def test_a_failing_formation_is_redone_by_the_reference():
    over = ["sim.t_final=1.0", "initial.follower_error=[[0, 0, 0.6], [0, 0, 0], [0, 0, 0]]"]
    scn = load_scenario("formation-directed", over)
    cfg = dataclasses.replace(scn.to_domain().config, velocity_bound=0.4)  # follower 1 speeds past it
    b = scn.to_domain()
    want = simulate_law(b.params, b.pid, b.law, b.x0, cfg)
    assert want.exit_reason is ExitReason.DIVERGED and 0 < want.t.size < cfg.n_control + 1
    ok = load_scenario("formation-directed", ["sim.t_final=1.0"]).to_domain()
    b1, b2 = scn.to_domain(), scn.to_domain()
    got = simulate_law_fast(b1.params, b1.pid, b1.law, b1.x0, cfg)
    assert got.exit_reason is want.exit_reason and got.message == want.message
    np.testing.assert_array_equal(got.states, want.states)
    both = simulate_many_fast(ok.params, ok.pid, [ok.law, b2.law], [ok.x0, b2.x0], cfg)
    assert both[0].exit_reason is ExitReason.FINISHED and both[1].message == want.message


class _Sink:
    def __init__(self):
        self.started, self.blocks = 0, []

    def start(self, n_agents, dt, control_dt):
        self.started += 1

    def add(self, samples):
        self.blocks.append(np.array(samples.states))


def test_streaming_progress_and_chunks(monkeypatch):
    monkeypatch.setattr(fast, "CHUNK_SECONDS", 1e-4)  # many small chunks
    monkeypatch.setattr(fast, "FLUSH_SAMPLES", 50)
    scn, b = _built("formation-directed-delay", [], t_final=1.0)
    sink, seen = _Sink(), []
    got = simulate_law_fast(b.params, b.pid, b.law, b.x0, b.config, progress=seen.append, sink=sink)
    assert sink.started == 1 and len(sink.blocks) > 2
    np.testing.assert_array_equal(np.concatenate(sink.blocks), got.states)  # every sample once, in order
    assert seen == sorted(seen) and seen[-1] == 1.0 and len(seen) > 2


def test_stop_flag_interrupts_at_a_finished_step(monkeypatch):
    monkeypatch.setattr(fast, "CHUNK_SECONDS", 1e-4)
    scn, b = _built("formation-directed", [], t_final=2.0)
    stop, sink = StopFlag(), _Sink()
    calls = []

    def progress(f):
        calls.append(f)
        if len(calls) == 3:
            stop.set("SIGINT")

    got = simulate_law_fast(b.params, b.pid, b.law, b.x0, b.config, progress=progress, sink=sink, stop=stop)
    assert got.exit_reason is ExitReason.INTERRUPTED
    assert "interrupted by SIGINT" in got.message
    k = got.t.size
    assert 0 < k < b.config.n_control + 1
    assert np.concatenate(sink.blocks).shape[0] == k
    b2 = scn.to_domain()
    want = simulate_law(b2.params, b2.pid, b2.law, b2.x0, b2.config)
    np.testing.assert_allclose(got.states, want.states[:k], atol=1e-12)
    assert set(got.agent_exit) == {ExitReason.INTERRUPTED.value}


def test_trackers_run_the_parallel_kernel_too():
    """Above SERIAL_BELOW nodes the parallel kernel runs: it equals the serial one."""
    from uavgames.control.attitude import AttitudePID
    from uavgames.control.backstepping import BacksteppingGains
    from uavgames.control.trajectory import SeedPath
    from uavgames.models.quadrotor import QuadrotorParams
    from uavgames.sim.laws import OffsetReference

    n = fast.SERIAL_BELOW + 6
    rng = np.random.default_rng(4)
    off = rng.normal(size=(n, 3)) * [1.0, 1.0, 0.1]
    x0 = np.zeros((n, 12))
    x0[:, :3] = off + [0, 0, 1] + rng.normal(scale=0.05, size=(n, 3))
    ref = OffsetReference(SeedPath(shape="circle", ramp_start=0.0, track_start=1.0), off)
    cfg = SimConfig(t_final=0.5, stop_on="all")
    args = (QuadrotorParams(), BacksteppingGains(), AttitudePID(), ref, x0, cfg)
    par = simulate_fast(*args)
    sub = simulate_fast(*args[:3], OffsetReference(ref.traj, off[:10]), x0[:10], cfg)
    assert par.exit_reason is sub.exit_reason is ExitReason.FINISHED
    np.testing.assert_allclose(par.states[:, :10], sub.states, atol=1e-13)


def test_formation_run_many_equals_run():
    """The kind's batched run (what uavgames sweep calls) gives each scenario's own run, metrics included."""
    from uavgames.formation.run import run, run_many

    scns = [load_scenario("formation-directed-loss", MOVING + [f"links.seed={s}", f"links.loss.p={p}",
                                                               "links.packet_period=0.01", "sim.t_final=1.0"])
            for s, p in ((0, 0.1), (1, 0.5), (2, 0.0))]
    scns.append(load_scenario("formation-directed", MOVING + ["sim.t_final=1.0", "sim.engine=reference"]))
    many = run_many(scns)
    for scn, got in zip(scns, many):
        want = run(scn)
        assert got.config is scn and got.exit_reason is want.exit_reason
        assert got.metrics.keys() == want.metrics.keys()
        for k in want.metrics:
            np.testing.assert_allclose(got.metrics[k], want.metrics[k], rtol=1e-9, atol=1e-12, err_msg=k)
    assert many[0].metrics["worst_rms_formation_error_m"] != many[1].metrics["worst_rms_formation_error_m"]


@pytest.mark.parametrize("bound", [{"velocity_bound": 0.4}, {"attitude_limit": 0.05}], ids=["diverged", "tilt"])
@pytest.mark.parametrize("sample_dt", [None, 0.01])
def test_batched_failures_end_as_the_reference_ends(bound, sample_dt):
    """A formation that fails inside a batch is replayed on the kernel and ended the reference's way: the same
    exit reason, message, agents' fates, stored samples (the offending state last) and metrics."""
    from uavgames.sim.metrics import formation_metrics, tracking_metrics

    over = ["sim.t_final=1.0", "initial.follower_error=[[0, 0.3, 0.6], [0, 0, 0], [0, 0, 0]]"]
    scn = load_scenario("formation-directed", over)
    cfg = dataclasses.replace(scn.to_domain().config, sample_dt=sample_dt, **bound)
    b = scn.to_domain()
    want = simulate_law(b.params, b.pid, b.law, b.x0, cfg)
    assert want.exit_reason is not ExitReason.FINISHED and 0 < want.t_last < 1.0
    ok, bad = load_scenario("formation-directed", ["sim.t_final=1.0"]).to_domain(), scn.to_domain()
    got = simulate_many_fast(ok.params, ok.pid, [bad.law, ok.law], [bad.x0, ok.x0], cfg)[0]
    assert got.exit_reason is want.exit_reason and got.message == want.message
    np.testing.assert_array_equal(got.agent_exit, want.agent_exit)
    np.testing.assert_allclose(got.agent_t_end, want.agent_t_end, atol=1e-12)
    assert got.t_last == pytest.approx(want.t_last) and got.sample_every == want.sample_every
    _close(got, want)
    for f in (tracking_metrics, formation_metrics):
        a, w = f(got), f(want)
        assert a.keys() == w.keys()
        for key in w:
            np.testing.assert_allclose(a[key], w[key], rtol=1e-10, atol=1e-14, err_msg=key)


def test_a_single_failing_formation_streams_every_sample_once():
    over = ["sim.t_final=1.0", "initial.follower_error=[[0, 0.3, 0.6], [0, 0, 0], [0, 0, 0]]"]
    scn = load_scenario("formation-directed", over)
    cfg = dataclasses.replace(scn.to_domain().config, velocity_bound=0.4)
    b, b2 = scn.to_domain(), scn.to_domain()
    want = simulate_law(b.params, b.pid, b.law, b.x0, cfg)
    sink = _Sink()
    got = simulate_law_fast(b2.params, b2.pid, b2.law, b2.x0, cfg, sink=sink)
    assert got.exit_reason is want.exit_reason and got.message == want.message
    _close(got, want)
    np.testing.assert_array_equal(np.concatenate(sink.blocks), got.states)


def test_formation_ideal_inner_loop_equals_reference():
    scn, b = _built("formation-directed-delay", ["sim.inner_loop=ideal"], t_final=3.0)
    want = simulate_law(b.params, b.pid, b.law, b.x0, b.config)
    b2 = scn.to_domain()
    _close(simulate_law_fast(b2.params, b2.pid, b2.law, b2.x0, b2.config), want)
