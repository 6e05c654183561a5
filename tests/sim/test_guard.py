"""What the simulator checks before it computes (budgets, shapes), how it streams its samples to a
sink, how it stops on request, and how an overflow from a finite state ends (a 'diverged' exit)."""

from __future__ import annotations

import time

import numpy as np
import pytest

from uavgames.control.attitude import AttitudePID
from uavgames.control.backstepping import BacksteppingGains
from uavgames.control.trajectory import Hover, SeedPath
from uavgames.core.registry import builtin_names, load_scenario, run
from uavgames.errors import BudgetError, NotFiniteError, ShapeError
from uavgames.models.layout import N_STATE, POS
from uavgames.models.quadrotor import QuadrotorParams
from uavgames.sim import guard, quadsim
from uavgames.sim.guard import STEP_BUDGET, StopFlag, check_budget, memory_budget
from uavgames.sim.quadsim import OffsetReference, SimConfig, TrackingLaw, simulate, simulate_law, simulate_per_agent
from uavgames.sim.result import ExitReason

P = QuadrotorParams()
G = BacksteppingGains()
PID = AttitudePID()
FIELDS = ("t", "states", "pos_ref", "vel_ref", "force_des", "euler_des", "thrust", "torque", "rotor_speed")


def _hover(n: int = 1):
    x0 = np.zeros((n, N_STATE))
    x0[:, POS] = [0.1, 0.0, 1.0]
    return x0, OffsetReference(Hover(), np.zeros((n, 3)))


class Recorder:
    """A sink that keeps copies of the blocks and when they came."""

    def __init__(self):
        self.started, self.blocks, self.walls = None, [], []

    def start(self, n_agents, dt, control_dt):
        self.started = (n_agents, dt, control_dt)

    def add(self, samples):
        self.blocks.append({f: np.array(getattr(samples, f)) for f in FIELDS})
        self.walls.append(time.monotonic())

    def joined(self, name):
        return np.concatenate([b[name] for b in self.blocks])


# ------------------------------------------------------------------ budgets

def test_memory_budget_refuses_before_allocating():
    x0, ref = _hover()
    cfg = SimConfig(t_final=40.0, dt=1e-6, control_dt=1e-6)  # 4e7 samples: ~10 GB of time series
    t0 = time.perf_counter()
    with pytest.raises(BudgetError) as err:
        simulate(P, G, PID, ref, x0, cfg)
    assert time.perf_counter() - t0 < 2.0  # refused, not allocated
    msg = str(err.value)
    assert "GiB" in msg and "memory budget" in msg and "t_final" in msg and "control_dt" in msg and "agents" in msg


def test_step_budget_refuses_tiny_steps():
    x0, ref = _hover()
    cfg = SimConfig(t_final=40.0, dt=1e-7, control_dt=0.002)  # 4e8 RK4 steps
    with pytest.raises(BudgetError, match=r"4e\+08 agent-steps, over the step budget of 5e\+07.*sim.dt"):
        simulate(P, G, PID, ref, x0, cfg)
    with pytest.raises(BudgetError, match="step budget"):
        simulate_per_agent(P, G, PID, ref, x0, cfg)


def test_budget_numbers():
    assert memory_budget() <= guard.MEMORY_BUDGET_CAP == 4 * 2**30
    assert STEP_BUDGET == 50_000_000
    check_budget(15_001, (1000,), 15_000, 0.002, 0.002)  # the README's Monte-Carlo example is allowed
    with pytest.raises(BudgetError):
        check_budget(10, (1,), STEP_BUDGET + 1, 0.002, 1e-9)


@pytest.mark.parametrize("name", [n for n in builtin_names() if load_scenario(n).kind in ("single", "formation")])
def test_every_builtin_quadrotor_scenario_is_within_budget(name):
    built = load_scenario(name).to_domain()
    cfg, n_agents = built.config, built.x0.shape[0]
    check_budget(cfg.n_control + 1, (n_agents,), cfg.n_control * cfg.substeps, cfg.control_dt, cfg.dt)
    assert n_agents * cfg.n_control * cfg.substeps <= 4 * 30_001


# ------------------------------------------------------------------ shapes named before the loop

def test_reference_rows_must_match_the_agents():
    x0, _ = _hover(3)
    ref5 = OffsetReference(Hover(), np.zeros((5, 3)))
    for sim in (simulate, simulate_per_agent):
        with pytest.raises(ShapeError, match=r"5 agent offsets \(shape \(5, 3\)\).*3 agents \(shape \(3, 12\)\)"):
            sim(P, G, PID, ref5, x0, SimConfig(t_final=0.1))

    def ref(t):  # a plain callable reference with 5 rows
        z = np.zeros((5, 3))
        return z, z, z, np.zeros(5)

    with pytest.raises(ShapeError, match=r"shape \(5, 3\).*states of shape \(3, 12\)"):
        simulate(P, G, PID, ref, x0, SimConfig(t_final=0.1))


def test_law_output_shapes_are_checked_at_the_first_call():
    x0, ref = _hover(3)

    class Wrong:
        def start(self, times, batch):
            pass

        def __call__(self, k, t, x):
            return np.zeros((2, 3)), np.zeros((3, 3)), np.zeros((3, 3)), np.zeros(3)

    with pytest.raises(ShapeError, match=r"desired force of shape \(2, 3\) for states of shape \(3, 12\)"):
        simulate_law(P, PID, Wrong(), x0, SimConfig(t_final=0.1))


def test_no_agents_is_a_shape_error():
    _, ref = _hover(1)
    with pytest.raises(ShapeError, match="N >= 1"):
        simulate(P, G, PID, ref, np.zeros((0, N_STATE)), SimConfig(t_final=0.1))


# ------------------------------------------------------------------ streaming to a sink

def test_sink_receives_every_sample_once_in_order_and_the_result_is_unchanged(monkeypatch):
    monkeypatch.setattr(quadsim, "FLUSH_SAMPLES", 97)  # many blocks, uneven sizes
    rng = np.random.default_rng(1)
    x0 = np.zeros((3, N_STATE))
    x0[:, POS] = rng.normal(scale=0.1, size=(3, 3)) + [0, 0, 1.0]
    ref = OffsetReference(SeedPath(shape="circle", ramp_start=0.0, track_start=1.0), rng.normal(size=(3, 3)) * 0.3)
    cfg = SimConfig(t_final=2.0)
    plain = simulate(P, G, PID, ref, x0, cfg)
    rec = Recorder()
    streamed = simulate(P, G, PID, ref, x0, cfg, sink=rec)
    assert rec.started == (3, cfg.dt, cfg.control_dt)
    assert max(len(b["t"]) for b in rec.blocks) <= 97 and len(rec.blocks) >= 1001 // 97
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(streamed, name), getattr(plain, name), err_msg=name)
        np.testing.assert_array_equal(rec.joined(name), getattr(plain, name), err_msg=name)


def test_sink_is_fed_at_least_once_a_second():
    x0, ref = _hover()
    law = TrackingLaw(ref, G, P)

    class Slow:  # about 1.5 ms of wall time per control period: 1200 periods take ~2 s
        def start(self, times, batch):
            law.start(times, batch)

        def __call__(self, k, t, x):
            time.sleep(0.0015)
            return law(k, t, x)

    rec = Recorder()
    t0 = time.monotonic()
    res = simulate_law(P, PID, Slow(), x0, SimConfig(t_final=2.4), sink=rec)
    walls = np.array([t0] + rec.walls)
    assert res.exit_reason is ExitReason.FINISHED
    assert len(rec.blocks) >= 2
    assert np.max(np.diff(walls)) < guard.FLUSH_SECONDS + 0.5, np.diff(walls)
    np.testing.assert_array_equal(rec.joined("t"), res.t)


def test_sink_after_divergence_gets_the_offending_sample():
    x0 = np.zeros((1, N_STATE))
    x0[0, 0], x0[0, 2] = 0.01, 1.0
    gains = BacksteppingGains(K1=(20, 20, 3), K2=(20, 20, 3))
    cfg = SimConfig(t_final=20.0, dt=0.1, control_dt=0.1, inner_loop="ideal", position_bound=10.0)
    rec = Recorder()
    res = simulate(P, gains, PID, OffsetReference(Hover(), np.zeros((1, 3))), x0, cfg, sink=rec)
    assert res.exit_reason is ExitReason.DIVERGED
    for name in FIELDS:
        np.testing.assert_array_equal(rec.joined(name), getattr(res, name), err_msg=name)


# ------------------------------------------------------------------ stop flag

@pytest.mark.parametrize("stop_on", ["any", "all"])
def test_stop_flag_ends_the_run_as_interrupted(stop_on):
    x0, ref = _hover(2)
    flag = StopFlag()
    seen = []

    def progress(frac):
        seen.append(frac)
        if frac >= 0.3:
            flag.set("SIGTERM")

    rec = Recorder()
    res = simulate(P, G, PID, ref, x0, SimConfig(t_final=2.0, stop_on=stop_on), progress=progress, sink=rec,
                   stop=flag)
    assert res.exit_reason is ExitReason.INTERRUPTED
    assert res.message.startswith("interrupted by SIGTERM at t = ")
    assert 0.55 <= res.t[-1] <= 0.7 and seen[-1] < 1.0
    assert list(res.agent_exit) == ["interrupted", "interrupted"]
    np.testing.assert_allclose(res.agent_t_end, res.t[-1])
    for name in FIELDS:
        assert np.all(np.isfinite(getattr(res, name))), name
        np.testing.assert_array_equal(rec.joined(name), getattr(res, name), err_msg=name)


def test_stop_flag_set_before_the_run_keeps_the_first_sample():
    x0, ref = _hover()
    flag = StopFlag()
    flag.set("SIGINT")
    flag.set("SIGTERM")  # the first reason stays
    res = simulate(P, G, PID, ref, x0, SimConfig(t_final=1.0), stop=flag)
    assert res.exit_reason is ExitReason.INTERRUPTED and res.t.shape == (1,)
    assert "SIGINT" in res.message


# ------------------------------------------------------------------ overflow from a finite state

def test_overflowing_graph_weight_is_a_diverged_exit():
    """Was: AttributeError 'NoneType' object has no attribute 'value' (the bad-state check ran on
    the last finite state, which is inside the bounds, and found no reason)."""
    scn = load_scenario("formation-directed", ["graph.adjacency=[[0,0,0],[1.0e+300,0,0],[0,1,0]]"])
    res = run(scn)
    assert res.exit_reason is ExitReason.DIVERGED
    assert "are not finite at t = " in res.message, res.message
    for name in ("states", "thrust", "torque", "force_des"):
        assert np.all(np.isfinite(getattr(res.sim, name))), name


def test_non_finite_desired_force_mid_run_is_diverged_and_at_start_is_named():
    x0, ref = _hover(2)
    law = TrackingLaw(ref, G, P)

    class Blows:
        def __init__(self, at):
            self.at = at

        def start(self, times, batch):
            law.start(times, batch)

        def __call__(self, k, t, x):
            f, p, v, y = law(k, t, x)
            if k >= self.at:
                f = f.copy()
                f[1, 0] = np.inf
            return f, p, v, y

    res = simulate_law(P, PID, Blows(10), x0, SimConfig(t_final=1.0))
    assert res.exit_reason is ExitReason.DIVERGED and "desired force of agent(s) [1] is not finite" in res.message
    assert res.t.shape == (10,) and list(res.agent_exit) == ["stopped", "diverged"]
    res_all = simulate_law(P, PID, Blows(10), x0, SimConfig(t_final=1.0, stop_on="all"))
    assert list(res_all.agent_exit) == ["finished", "diverged"] and res_all.t[-1] == pytest.approx(1.0)
    with pytest.raises(NotFiniteError, match="nothing was simulated"):
        simulate_law(P, PID, Blows(0), x0, SimConfig(t_final=1.0))
