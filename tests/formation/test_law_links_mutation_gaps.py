"""FormationLaw's leader row and logged targets, and the link-delay formulas, against hand-computed
values (mutation survivors of formation/law and formation/links, docs/mutation.md)."""

import numpy as np
import pytest

from uavgames.control.trajectory import SeedPath
from uavgames.formation.consensus import Formation
from uavgames.formation.law import FormationLaw
from uavgames.formation.links import DelaySpec, LinkDelays, link_delays
from uavgames.graphs.digraph import Digraph
from uavgames.models.layout import N_STATE, POS, VEL
from uavgames.models.quadrotor import QuadrotorParams

P = QuadrotorParams()


def test_leader_row_is_2_22_and_targets_are_leader_plus_offsets():
    form = Formation(Digraph([[0, 0], [1, 0]], [1, 0]), np.array([[1.0, 0, 0], [2.0, 0.5, 0]]))
    traj = SeedPath("circle", ramp_start=0.0, track_start=1.0, yaw=0.3)
    law = FormationLaw(form, traj, P)
    times = np.arange(401) * 0.01
    law.start(times, (3,))
    k = 250
    p_ref, v_ref, a_ref = (np.asarray(r)[k] for r in traj(times))
    x = np.zeros((3, N_STATE))
    x[:, POS] = [[0.2, -0.1, 0.9], [1.1, 0.1, 1.0], [2.2, 0.3, 1.1]]
    x[:, VEL] = [[0.05, 0.1, -0.02], [0.0, 0.2, 0.0], [0.1, 0.0, 0.1]]
    f, pos_ref, vel_ref, yaw = law(k, times[k], x)
    # (2.22) by hand: m (a_d + (1 + k1 k2) x1 + (k1 + k2) x2) + m g e3, K1 = (2, 2, 3), K2 = (1.5, 1.5, 3)
    k1, k2 = np.array([2.0, 2.0, 3.0]), np.array([1.5, 1.5, 3.0])
    x1, x2 = p_ref - x[0, POS], v_ref - x[0, VEL]
    f0 = P.mass * (a_ref + (1 + k1 * k2) * x1 + (k1 + k2) * x2) + [0.0, 0.0, P.mass * P.g]
    np.testing.assert_allclose(f[0], f0, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(pos_ref, [p_ref, x[0, POS] + [1.0, 0, 0], x[0, POS] + [2.0, 0.5, 0]], rtol=1e-15)
    np.testing.assert_allclose(vel_ref, [v_ref, x[0, VEL], x[0, VEL]], rtol=1e-15)
    np.testing.assert_array_equal(yaw, [0.3, 0.3, 0.3])


def test_yaw_defaults_to_zero_without_a_yaw_attribute():
    form = Formation(Digraph([[0.0]], [1.0]), np.zeros((1, 3)))

    class Still:
        def __call__(self, t):
            t = np.atleast_1d(t)
            return np.zeros(t.shape + (3,)) + [0, 0, 1.0], np.zeros(t.shape + (3,)), np.zeros(t.shape + (3,))

    law = FormationLaw(form, Still(), P)
    times = np.arange(11) * 0.01
    law.start(times, (2,))
    x = np.zeros((2, N_STATE))
    assert law(3, times[3], x)[3].tolist() == [0.0, 0.0]


def test_sinusoid_link_delay_formula():
    d = LinkDelays(np.array([0.1, 0.2]), amplitude=0.03, period=0.8, phase=np.array([0.0, 1.0]))
    for t in (0.0, 0.13, 0.5, 2.0):
        hand = np.array([0.1 + 0.03 * np.sin(2 * np.pi * t / 0.8), 0.2 + 0.03 * np.sin(2 * np.pi * t / 0.8 + 1.0)])
        np.testing.assert_allclose(d(t), hand, rtol=1e-14)


def test_sinusoid_phases_are_uniform_on_0_2pi():
    spec = DelaySpec(kind="sinusoid", tau=0.1, amplitude=0.05, period=1.0)
    ph = link_delays(spec, np.ones(4000, int), np.zeros(4000, int), np.random.default_rng(0)).phase
    assert ph.min() >= 0.0 and ph.max() < 2 * np.pi
    assert ph.min() < 0.01 and ph.max() > 2 * np.pi - 0.01
    assert np.mean(ph) == pytest.approx(np.pi, rel=0.03)


def test_per_link_delays_pick_the_sender_column():
    per = np.array([[0.0, 0.11, 0.12], [0.21, 0.0, 0.23], [0.31, 0.32, 0.0]])
    lead = np.array([0.01, 0.02, 0.03])
    spec = DelaySpec(kind="per-link", tau=0.4, per_link=per, leader=lead)
    dst = np.array([1, 1, 2, 3, 3, 2])
    src = np.array([0, 3, 1, 2, 1, 3])
    np.testing.assert_array_equal(link_delays(spec, dst, src, None)(0.0), [0.01, 0.12, 0.21, 0.32, 0.31, 0.23])
