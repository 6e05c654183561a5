"""Capture: Theorem 2 checked up front, the Lemma 3 bound against simulated capture times, (3.26)."""

from __future__ import annotations

import numpy as np
import pytest
from pursuit_cases import CAPTURE_RADIUS, DELTA0, PE_5_4, PE_10_9, params

from uavgames.errors import GameError, NotFiniteError, ParameterError
from uavgames.pursuit import ExactValue, captured, check_theorem2, lemma3_bound, nash_gaps, simulate_kinematic

SEEDS = {"pe-5-4": PE_5_4, "pe-10-9": PE_10_9}


def _random_starts(rng: np.random.Generator, count: int, lo: float, hi: float) -> np.ndarray:
    d = rng.normal(size=(count, 3))
    return d * (np.exp(rng.uniform(np.log(lo), np.log(hi), size=count)) / np.linalg.norm(d, axis=1))[:, None]


def test_captured_and_theorem2_up_front():
    assert list(captured(np.array([[0.1, 0.1, 0.1], [1.0, 0.0, 0.0]]), CAPTURE_RADIUS)) == [True, False]
    cond = check_theorem2(*params(PE_5_4), capture_radius=CAPTURE_RADIUS, delta0=DELTA0)
    assert cond.holds and cond.seed_holds
    with pytest.raises(GameError, match="starts captured"):
        check_theorem2(*params(PE_5_4), capture_radius=CAPTURE_RADIUS, delta0=[0.1, 0.0, 0.0])
    with pytest.raises(GameError, match="lambda_p"):
        check_theorem2(*params(dict(PE_5_4, lam_p=4.0)))
    with pytest.raises(ParameterError):
        check_theorem2(*params(PE_5_4), capture_radius=-1.0)
    with pytest.raises(NotFiniteError):
        captured([np.nan, 0.0, 0.0], CAPTURE_RADIUS)


@pytest.mark.parametrize("name", list(SEEDS))
def test_lemma3_bound_holds_on_simulated_capture_times(name):
    """(3.34) along every trajectory and (3.35) at capture, for 120 initial conditions 0.3-15 m."""
    game = SEEDS[name]
    rng = np.random.default_rng(3)
    starts = _random_starts(rng, 120, 0.3, 15.0)
    bound = lemma3_bound(starts, *params(game), CAPTURE_RADIUS)
    ev = ExactValue.of(*params(game))
    res = simulate_kinematic(starts, ev.velocities, None, 0.02, float(bound.t_bound.max()) + 1.0,
                             capture_radius=CAPTURE_RADIUS)
    assert res.captured.all()
    assert np.all(res.t_capture <= bound.t_bound)
    ratio = bound.t_bound / res.t_capture
    assert 1.0 < ratio.min() and ratio.max() < 20.0  # a bound, not a vacuous one
    dist = np.linalg.norm(res.delta, axis=-1)  # (K, G)
    envelope = bound.b1 * np.linalg.norm(starts, axis=1) * np.exp(-bound.b2 * res.t[:, None])
    live = res.t[:, None] <= res.t_end[None, :]
    assert np.all(dist[live] <= envelope[live] * (1 + 1e-9))


def test_lemma3_comparison_constants_bound_V_and_its_rate_on_the_sublevel_set():
    rng = np.random.default_rng(11)
    d0 = np.array([[4.0, -1.0, 2.0]])
    bound = lemma3_bound(d0, *params(PE_10_9), CAPTURE_RADIUS)
    ev = ExactValue.of(*params(PE_10_9))
    pts = rng.uniform(-1, 1, size=(20000, 3)) * bound.extent[0] * rng.uniform(0, 1, size=(20000, 1)) ** 3
    V = ev.value(pts)
    pts = pts[(V <= ev.value(d0)[0]) & (np.linalg.norm(pts, axis=1) > 1e-9)]
    V = ev.value(pts)
    r2 = np.sum(pts ** 2, axis=1)
    vp, ve = ev.velocities(pts)
    rate = np.sum(ev.gradient(pts) * (vp - ve), axis=1)
    assert np.all(V >= bound.a1[0] * r2 * (1 - 1e-9)) and np.all(V <= bound.a2[0] * r2 * (1 + 1e-9))
    assert np.all(-rate >= bound.a3[0] * r2 * (1 - 1e-9))


def test_no_global_exponential_constants_exist():
    """Theorem 3 / (3.34) 'globally': constants found for a small start fail for a far one (seed-notes P6)."""
    near = lemma3_bound(np.array([[0.5, 0.2, -0.1]]), *params(PE_5_4), CAPTURE_RADIUS)
    far0 = np.array([[30.0, -20.0, 10.0]])
    far = lemma3_bound(far0, *params(PE_5_4), CAPTURE_RADIUS)
    assert far.b2[0] < near.b2[0] / 10.0
    ev = ExactValue.of(*params(PE_5_4))
    res = simulate_kinematic(far0, ev.velocities, None, 0.05, 40.0, capture_radius=CAPTURE_RADIUS)
    dist = np.linalg.norm(res.delta[:, 0], axis=-1)
    envelope = near.b1[0] * np.linalg.norm(far0) * np.exp(-near.b2[0] * res.t)
    assert np.any(dist > envelope)
    assert res.t_capture[0] <= far.t_bound[0]


def test_lemma3_bad_inputs():
    with pytest.raises(GameError, match="starts captured"):
        lemma3_bound(np.array([[0.1, 0.0, 0.0]]), *params(PE_5_4), CAPTURE_RADIUS)
    with pytest.raises(NotFiniteError):
        lemma3_bound(np.array([[np.nan, 1.0, 0.0]]), *params(PE_5_4), CAPTURE_RADIUS)
    with pytest.raises(GameError):
        lemma3_bound(DELTA0, *params(dict(PE_5_4, R_e=0.05 * np.eye(3))), CAPTURE_RADIUS)


@pytest.mark.parametrize("name", list(SEEDS))
def test_nash_inequalities_3_26_by_unilateral_deviations(name):
    game = SEEDS[name]
    rng = np.random.default_rng(5)
    starts = np.array([DELTA0, [0.3, -0.2, 0.1], [0.05, 0.02, -0.04]])
    gaps = nash_gaps(starts, *params(game), rng=rng, n_deviations=6, eps=0.3, horizon=0.4, dt=2e-3)
    scale = gaps.value[:, None]
    assert np.all(gaps.gap_pursuer > 1e-6 * scale)  # the pursuer deviating increases the cost
    assert np.all(gaps.gap_evader > 1e-6 * scale)  # the evader deviating decreases it
    # Lemma 2: the gap is the integral of the Hamiltonian at grad V* along the deviation
    np.testing.assert_allclose(gaps.gap_pursuer, gaps.hamiltonian_pursuer, rtol=1e-6, atol=1e-9 * scale.max())
    np.testing.assert_allclose(gaps.gap_evader, -gaps.hamiltonian_evader, rtol=1e-6, atol=1e-9 * scale.max())


def test_nash_gaps_bad_inputs():
    with pytest.raises(ParameterError, match="Generator"):
        nash_gaps(DELTA0, *params(PE_5_4), rng=np.random.RandomState(0))
    with pytest.raises(ParameterError):
        nash_gaps(DELTA0, *params(PE_5_4), rng=np.random.default_rng(0), eps=1.5)
    with pytest.raises(GameError):
        nash_gaps(DELTA0, *params(dict(PE_5_4, lam_e=6.0)), rng=np.random.default_rng(0))
