"""Formation scenarios on the full quadrotor cascade; per-agent law vs batched law."""

import numpy as np
import pytest

from uavgames.control.trajectory import SeedPath
from uavgames.core.registry import load_scenario, run
from uavgames.formation.consensus import Formation, consensus_errors_agent, formation_force
from uavgames.formation.law import FormationLaw
from uavgames.formation.links import DelaySpec, LossSpec
from uavgames.graphs import Digraph
from uavgames.models.layout import N_STATE, POS, POSVEL, VEL
from uavgames.models.quadrotor import QuadrotorParams

P = QuadrotorParams()


@pytest.mark.parametrize("loss", ["none", "bernoulli"])
def test_law_forces_equal_per_agent_distributed_computation_with_delays(loss):
    """Each follower's force from its own state + what its in-links delivered
    (delayed, lossy) equals the batched law's force to 1e-12."""
    graph = Digraph([[0, 1, 0], [1, 0, 1], [0, 1, 0]], [1, 0, 0.5])
    form = Formation(graph, np.array([[1.5, 0, 0], [3, 0, 0], [4.5, 0, 0]]))
    law = FormationLaw(form, SeedPath("circle", ramp_start=0.0, track_start=1.0), P,
                       delay=DelaySpec(kind="sinusoid", tau=0.05, amplitude=0.03, period=0.7),
                       loss=LossSpec(kind=loss, p=0.3), rng=np.random.default_rng(5))
    times = np.arange(201) * 0.002
    law.start(times, (4,))
    rng = np.random.default_rng(0)
    A, g = np.asarray(graph.adjacency), np.asarray(graph.pinning)
    acc = law._ref[2]
    for k, t in enumerate(times):
        x = rng.normal(size=(4, N_STATE))
        f, _, _, _ = law(k, t, x)
        rx = law.buffer.receive(t)  # what each link holds now (same call the law made)
        e = law.edges
        for i in range(3):
            msgs, leader = {}, None
            for idx in np.flatnonzero(e.dst == i + 1):
                src = int(e.src[idx])
                if src == 0:
                    leader = (rx[idx, POS], rx[idx, VEL])
                else:
                    msgs[src - 1] = (rx[idx, POS], rx[idx, VEL], form.offsets[src - 1])
            ep, ev = consensus_errors_agent(i, A[i], g[i], x[i + 1, POS], x[i + 1, VEL], form.offsets[i], msgs, leader)
            np.testing.assert_allclose(f[i + 1], formation_force(ep, ev, acc[k], form.gains, P), atol=1e-12)


@pytest.fixture(scope="module", params=["formation-undirected", "formation-directed", "formation-2uav-circle",
                                        "formation-2uav-figure8", "formation-directed-loss"])
def no_delay_run(request):
    r = run(load_scenario(request.param))
    return request.param, r, r.built


def test_no_delay_formations_converge(no_delay_run):
    """Seed graphs without delay (the last one with 100 Hz packets and 10 % loss, section 2.4.1)."""
    name, r, b = no_delay_run
    res, m = r.sim, r.metrics
    assert res.exit_reason.value == "finished", res.message
    n = b.formation.n
    assert len(m["rms_formation_error_m"]) == n and len(m["final_formation_error_m"]) == n
    assert m["worst_final_formation_error_m"] < 0.01
    assert max(m["max_formation_error_m"]) < 1.0
    # offsets are kept: final positions are the leader's plus Delta_i
    final = res.states[-1, 1:, POS] - res.states[-1, 0, POS]
    np.testing.assert_allclose(final, b.formation.offsets, atol=0.01)


def test_two_second_delay_physical_links():
    """The 2 s link delay of section 2.4.3.3: the physical model stays bounded
    but lags far more than without delay (numbers recorded in the closing note)."""
    delayed = run(load_scenario("formation-directed-delay", ["seed_form.enabled=false", "sim.t_final=40"]))
    plain = run(load_scenario("formation-directed-delay", ["seed_form.enabled=false", "sim.t_final=40",
                                                                           "links.delay.tau=0"]))
    assert delayed.exit_reason.value == plain.exit_reason.value == "finished"
    assert delayed.metrics["worst_rms_formation_error_m"] > 3 * plain.metrics["worst_rms_formation_error_m"]


def test_links_deliver_the_delayed_history():
    """Rebuild what each link must hold from the pushed history and the delays
    (linear interpolation at t - tau_e), independently of LinkBuffer.receive."""
    graph = Digraph([[0, 1], [1, 0]], [1, 0])
    form = Formation(graph, np.zeros((2, 3)))
    law = FormationLaw(form, SeedPath("circle"), P, delay=DelaySpec(kind="sinusoid", tau=0.013, amplitude=0.004,
                                                                     period=0.3), rng=np.random.default_rng(1))
    dt = 0.002
    times = np.arange(101) * dt
    law.start(times, (3,))
    rng = np.random.default_rng(2)
    hist = []
    for k, t in enumerate(times):
        x = rng.normal(size=(3, N_STATE))
        hist.append(x[:, POSVEL].copy())
        law(k, t, x)
        tau = law.buffer.delay(t)
        s = np.maximum(t - tau, 0.0) / dt
        for e, src in enumerate(law.edges.src):
            i0 = int(np.floor(s[e] + 1e-9))
            fr = s[e] - i0
            want = hist[i0][src] if fr < 1e-12 else (1 - fr) * hist[i0][src] + fr * hist[i0 + 1][src]
            np.testing.assert_allclose(law.buffer.receive(t)[e], want, atol=1e-12)


def test_leader_acceleration_policy_changes_unpinned_forces():
    """(2.43) needs V_0' at every follower (seed-notes N14): with 'pinned' or
    'none' the forces of followers without it differ from (2.43) by m V_0'."""
    graph = Digraph([[0, 0], [1, 0]], [1, 0])
    form = Formation(graph, np.array([[0.0, -3, 0], [0, -6, 0]]))
    traj = SeedPath("circle", ramp_start=0.0, track_start=0.5)
    times = np.arange(401) * 0.002
    x = np.zeros((3, N_STATE))
    x[:, POS] = form.node_offsets + [0, 0, 1]
    forces = {}
    for policy in ("all", "pinned", "none"):
        law = FormationLaw(form, traj, P, leader_accel=policy)
        law.start(times, (3,))
        forces[policy] = law(300, times[300], x)[0]
    a0 = traj(times[300])[2]
    assert np.linalg.norm(a0) > 0.1
    np.testing.assert_allclose(forces["all"][1:] - forces["none"][1:], P.mass * np.vstack([a0, a0]), atol=1e-12)
    np.testing.assert_allclose(forces["pinned"][1], forces["all"][1], atol=1e-12)  # follower 1 is pinned
    np.testing.assert_allclose(forces["pinned"][2], forces["none"][2], atol=1e-12)  # follower 2 is not
