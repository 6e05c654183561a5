"""FormationLaw.__post_init__ / start against hand-derived values: the leader-acceleration masks,
the control period from the time grid, the loss mask and delays it builds (same generator), and
interpolation only without loss (mutation survivors, docs/mutation.md)."""

import numpy as np
import pytest

from uavgames.control.trajectory import SeedPath
from uavgames.formation.consensus import Formation
from uavgames.formation.law import FormationLaw
from uavgames.formation.links import DelaySpec, LossSpec
from uavgames.graphs.digraph import Digraph
from uavgames.models.layout import N_STATE, POS
from uavgames.models.quadrotor import QuadrotorParams

P = QuadrotorParams()
# follower 1 pinned (g = 1), 2 not, 3 pinned with g = 0.5; 2 <- 1, 3 <- 2, 1 <- 3
GRAPH = Digraph([[0, 0, 1], [1, 0, 0], [0, 1, 0]], [1.0, 0.0, 0.5])
FORM = Formation(GRAPH, np.array([[1.0, 0, 0], [2.0, 0, 0], [3.0, 0, 0]]))
TRAJ = SeedPath("circle", ramp_start=0.0, track_start=1.0)


def _forces(policy):
    law = FormationLaw(FORM, TRAJ, P, leader_accel=policy)
    times = np.arange(301) * 0.01
    law.start(times, (4,))
    x = np.zeros((4, N_STATE))
    x[:, POS] = [[0, 0, 1.0], [1.1, 0, 1], [2.0, 0.1, 1], [3.0, 0, 0.9]]
    return law(250, times[250], x)[0][1:], TRAJ(times[250])[2]


@pytest.mark.parametrize("policy, mask", [("all", [1, 1, 1]), ("pinned", [1, 0, 1]), ("none", [0, 0, 0])])
def test_leader_accel_reaches_the_pinned_set(policy, mask):
    """(2.43): a follower that knows V_0' gets m V_0' more force than one that does not;
    "pinned" = the followers with g_i > 0 (here g = 1, 0, 0.5)."""
    f, a0 = _forces(policy)
    f_none, _ = _forces("none")
    assert np.linalg.norm(a0) > 0.1
    np.testing.assert_allclose(f - f_none, P.mass * np.outer(mask, a0), atol=1e-12)


def _run(law, times, upto):
    """Push node states x[i, POS] = (100 i + k, 0, 0) for k = 0..upto through the law."""
    law.start(times, (4,))
    x = np.zeros((4, N_STATE))
    for k in range(upto + 1):
        x[:, POS] = np.c_[100.0 * np.arange(4) + k, np.zeros((4, 2))]
        law(k, times[k], x)
    return law.buffer.receive(times[upto])[:, 0]


def test_no_loss_interpolates_between_packets():
    """tau = 0.015 s, Tp = dt = 0.01 s: at step 5 each link holds its sender at step 3.5."""
    law = FormationLaw(FORM, TRAJ, P, delay=DelaySpec(tau=0.015))
    got = _run(law, np.arange(11) * 0.01, 5)
    np.testing.assert_allclose(got, 100.0 * law.edges.src + 3.5, rtol=1e-12)


def test_with_loss_the_newest_delivered_packet_is_held():
    law = FormationLaw(FORM, TRAJ, P, delay=DelaySpec(tau=0.015), loss=LossSpec(kind="bernoulli", p=0.0))
    got = _run(law, np.arange(11) * 0.01, 5)
    np.testing.assert_array_equal(got, 100.0 * law.edges.src + 3.0)  # held, not interpolated


def test_two_sample_grid_uses_its_own_step():
    law = FormationLaw(FORM, TRAJ, P, delay=DelaySpec(tau=0.005))
    got = _run(law, np.array([0.0, 0.01]), 1)
    np.testing.assert_allclose(got, 100.0 * law.edges.src + 0.5, rtol=1e-12)


def test_one_sample_grid_starts():
    law = FormationLaw(FORM, TRAJ, P)
    got = _run(law, np.array([0.0]), 0)
    np.testing.assert_array_equal(got, 100.0 * law.edges.src)


def test_loss_mask_and_phases_come_from_the_law_generator():
    """With a Bernoulli loss and a sinusoid delay, start draws the loss mask of
    n_steps // every + 2 packets, then one phase per link, from ``rng`` in that order."""
    loss = LossSpec(kind="bernoulli", p=0.3)
    delay = DelaySpec(kind="sinusoid", tau=0.02, amplitude=0.01, period=0.5)
    law = FormationLaw(FORM, TRAJ, P, delay=delay, loss=loss, rng=np.random.default_rng(5))
    law.start(np.arange(101) * 0.01, (4,))
    rng = np.random.default_rng(5)
    E = law.edges.size
    want = loss.sample(102, E, rng)
    np.testing.assert_array_equal(law.delivered, want)
    np.testing.assert_array_equal(law.buffer.delay.phase, rng.uniform(0.0, 2 * np.pi, E))


def test_per_link_delays_follow_the_edges():
    per = np.array([[0.0, 0.0, 0.03], [0.01, 0.0, 0.0], [0.0, 0.02, 0.0]])
    lead = np.array([0.04, 0.05, 0.06])
    law = FormationLaw(FORM, TRAJ, P, delay=DelaySpec(kind="per-link", per_link=per, leader=lead))
    law.start(np.arange(11) * 0.01, (4,))
    e = law.edges
    hand = [lead[d - 1] if s == 0 else per[d - 1, s - 1] for d, s in zip(e.dst, e.src)]
    assert sorted(zip(e.dst.tolist(), e.src.tolist())) == [(1, 0), (1, 3), (2, 1), (3, 0), (3, 2)]
    np.testing.assert_array_equal(law.buffer.delay(0.3), hand)
