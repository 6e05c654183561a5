"""On-policy IRL critic (seed section 3.4, Algorithm 1): learned against the exact value on pe-5-4.

The critic is checked against :class:`~uavgames.pursuit.value.ExactValue` (the scalar HJI root,
independent of the learner), its gradient against finite differences of its own value, its
reinforcement against Simpson's rule on the recorded samples, and its hot path against the public
policies and costs of :mod:`uavgames.pursuit.game`.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from pursuit_cases import PE_5_4, params

from uavgames.core.registry import load_scenario
from uavgames.errors import GameError, NotFiniteError, ParameterError, RateError, ShapeError
from uavgames.pursuit import ExactValue, PursuitGame, hji_residual, simulate_kinematic
from uavgames.pursuit.game import evader_policy, input_cost, input_cost_at_policy, pursuer_policy
from uavgames.pursuit.critic import BASIS_FUNCTIONS, DEFAULT_FUNCTIONS, CriticBasis, critic_gradient, critic_value
from uavgames.pursuit.irl import _Learner, critic_grad_rel_error, learn_online

T = 0.01  # the seed's reinforcement interval (section 3.6)
ALPHA = 1e5


@pytest.fixture(scope="module")
def pe54():
    return load_scenario("pe-5-4").to_domain()


@pytest.fixture(scope="module")
def exact(pe54):
    return ExactValue.of_game(pe54.game)


@pytest.fixture(scope="module")
def learned(pe54):
    """pe-5-4 from its scenario start, restarts drawn with seed 0, until the weights settle (~2-4 s)."""
    return learn_online(pe54.game, pe54.xi_p0, pe54.xi_e0, T=T, dt=T, t_final=20.0,
                        capture_radius=pe54.capture_radius, alpha=ALPHA, episodes=200, rng=np.random.default_rng(0))


def test_learns_the_exact_gradient_on_pe_5_4_while_capturing(learned, pe54, exact):
    r = learned
    assert r.converged and r.n_episodes < 200
    assert np.all(r.captured), "the pursuer captures in every episode, while learning"
    np.testing.assert_array_equal(r.starts[0], [pe54.xi_p0, pe54.xi_e0])
    assert critic_grad_rel_error(r, exact, pe54.capture_radius) <= 0.02  # every state of every episode
    assert critic_grad_rel_error(r, exact, pe54.capture_radius, episode=0) <= 0.005  # the scenario's own game
    # weight history: one row per sample; the first is W0 (V0 = |delta|^2); the far-field weight ends at
    # q / (3 (lam_p - lam_e)) = 1 (seed-notes P5)
    assert r.weights.shape == (r.t.size, 6) and r.basis.functions == DEFAULT_FUNCTIONS
    np.testing.assert_array_equal(r.weights[0], r.W0)
    np.testing.assert_array_equal(r.W0, [1.0, 0, 0, 0, 0, 0])
    np.testing.assert_array_equal(r.episode_weights[-1], r.W)
    assert r.W[1] == pytest.approx(1.0, abs=2e-3)
    # restarts: from the pursuer's start, evader at 0.5-1 times the first distance
    d0 = np.linalg.norm(r.starts[:, 0] - r.starts[:, 1], axis=-1)
    assert np.all((d0 >= 0.5 * d0[0] - 1e-12) & (d0 <= d0[0] + 1e-12))
    np.testing.assert_array_equal(r.starts[:, 0], np.broadcast_to(pe54.xi_p0, r.starts[:, 0].shape))


def test_td_residual_decreases(learned):
    r = learned
    rel = np.array([r.td_rms(k) for k in range(r.n_episodes)])
    assert rel[0] > 0.05  # V0 = |delta|^2 is far from the value
    assert np.median(rel[-5:]) < 1e-3 * rel[0]
    assert np.all(np.isfinite(rel))


def test_learned_policies_are_the_nash_policies_on_an_independent_game(learned, pe54, exact):
    """A fresh Nash game (simulated with the exact value): the learned critic's gradient and its tanh
    policies (3.39) at those states against the exact ones."""
    res = simulate_kinematic(pe54.xi_p0 - pe54.xi_e0, exact.velocities, None, 0.005, 10.0,
                             capture_radius=pe54.capture_radius)
    d = res.delta[:, 0][np.linalg.norm(res.delta[:, 0], axis=-1) >= pe54.capture_radius]
    g_exact = exact.gradient(d)
    g = critic_gradient(learned.W, d, learned.basis)
    assert np.max(np.linalg.norm(g - g_exact, axis=-1) / np.linalg.norm(g_exact, axis=-1)) < 0.005
    vp, ve = exact.velocities(d)
    gm = pe54.game
    assert np.max(np.abs(pursuer_policy(g, gm.lam_p, gm.r_p) - vp)) < 0.01 * gm.lam_p
    assert np.max(np.abs(evader_policy(g, gm.lam_e, gm.r_e) - ve)) < 0.01 * gm.lam_e
    # the learned V itself: V(delta) - V(0) against the exact value (up to 1 %)
    v = critic_value(learned.W, d, learned.basis)
    np.testing.assert_allclose(v, exact.value(d), rtol=0.01)


@pytest.mark.parametrize("tie", [True, False])
def test_critic_gradient_matches_finite_differences(pe54, tie):
    rng = np.random.default_rng(3)
    basis = CriticBasis.for_game(pe54.game, 2.7, tie_axes=tie, functions=BASIS_FUNCTIONS)
    W = rng.normal(size=basis.n_weights)
    d = np.concatenate([rng.uniform(-3.0, 3.0, (40, 3)), rng.uniform(-0.05, 0.05, (10, 3))])
    h = 1e-6
    fd = np.stack([(critic_value(W, d + h * e, basis) - critic_value(W, d - h * e, basis)) / (2 * h)
                   for e in np.eye(3)], axis=-1)
    g = critic_gradient(W, d, basis)
    np.testing.assert_allclose(g, fd, rtol=1e-6, atol=1e-7)
    assert g.shape == d.shape and basis.n_weights == (7 if tie else 21)


def test_basis_fits_the_exact_gradient_and_polynomials_cannot(pe54, exact):
    """Seed-notes P14: least-squares fit (relative) of the exact gradient on a Nash game's states."""
    res = simulate_kinematic(pe54.xi_p0 - pe54.xi_e0, exact.velocities, None, 0.01, 10.0,
                             capture_radius=pe54.capture_radius)
    d = res.delta[:, 0][np.linalg.norm(res.delta[:, 0], axis=-1) >= pe54.capture_radius]
    g = exact.gradient(d)
    w = 1.0 / np.linalg.norm(g, axis=-1)

    def best(columns):  # columns: (K, 3, m) gradients of the basis
        A = (columns * w[:, None, None]).reshape(-1, columns.shape[-1])
        W = np.linalg.lstsq(A, (g * w[:, None]).ravel(), rcond=None)[0]
        return np.max(np.linalg.norm(columns @ W - g, axis=-1) * w)

    basis = CriticBasis.for_game(pe54.game, 2.7)
    ours = np.stack([critic_gradient(np.eye(basis.n_weights)[i], d, basis) for i in range(basis.n_weights)], -1)
    a = np.abs(d)
    poly = np.stack([2 * d, 3 * a * d, 4 * d ** 3], axis=-1)  # d^2, |d|^3, d^4 per axis, tied
    assert best(ours) < 0.005
    assert best(poly) > 0.05


def test_one_game_is_not_enough(pe54, exact):
    """Seed-notes P16: a single game from the scenario start leaves the critic far from the value."""
    r = learn_online(pe54.game, pe54.xi_p0, pe54.xi_e0, T=T, dt=T, t_final=20.0, capture_radius=0.25, alpha=ALPHA)
    assert r.n_episodes == 1 and r.captured[0] and not r.converged
    assert critic_grad_rel_error(r, exact, 0.25) > 0.2


def test_minus_v_solves_the_hji_too(pe54, exact):
    """Seed-notes P15: G is even, so -V solves (3.19) as well; its policies run apart (the guard's reason)."""
    d = np.random.default_rng(1).uniform(-3.0, 3.0, (200, 3))
    g = exact.gradient(d)
    gm = pe54.game
    for grad in (g, -g):
        np.testing.assert_allclose(hji_residual(d, grad, *params(PE_5_4), relative=True), 0.0, atol=1e-10)
    closing = np.sum(d * (pursuer_policy(-g, gm.lam_p, gm.r_p) - evader_policy(-g, gm.lam_e, gm.r_e)), axis=-1)
    assert np.all(closing > 0.0)  # d|delta|^2/dt > 0: the players separate
    basis = CriticBasis.for_game(gm, 2.7)
    assert basis.admissible(np.array([1.0, 0, 0, 0, 0, 0])) and not basis.admissible(-np.array([1.0, 0, 0, 0, 0, 0]))


def test_reinforcement_is_the_integral_of_the_running_cost(pe54):
    """(3.43) from the RK4 quadrature state against Simpson's rule on the samples (policy held: tiny alpha)."""
    r = learn_online(pe54.game, pe54.xi_p0, pe54.xi_e0, T=T, dt=T / 10, t_final=0.5, capture_radius=0.25,
                     alpha=1e-12)
    gm = pe54.game
    d = r.delta
    cost = np.sum(gm.q * d * d, -1) + input_cost(r.v_p, gm.lam_p, gm.r_p) - input_cost(r.v_e, gm.lam_e, gm.r_e)
    k = np.flatnonzero(r.td_mask)
    w = np.array([1, 4, 2, 4, 2, 4, 2, 4, 2, 4, 1]) * (T / 10) / 3.0
    simpson = np.array([w @ cost[i - 10:i + 1] for i in k])
    np.testing.assert_allclose(r.reinforcement[k], simpson, rtol=1e-7)
    assert np.all(r.td_residual[~r.td_mask] == 0.0) and k[0] == 10


def test_hot_path_equals_the_public_policies_and_costs(pe54):
    gm = pe54.game
    basis = CriticBasis.for_game(gm, 2.7)
    W = np.array([0.3, 0.9, 0.02, -0.05, -0.3, 0.5])
    lrn = _Learner(basis, gm, np.linalg.solve(basis.transform, W), W)
    for d in np.random.default_rng(5).uniform(-3.0, 3.0, (20, 3)):
        y = np.concatenate([d, np.zeros(3), [0.0]])
        f = lrn.deriv(y)
        p = critic_gradient(W, d, basis)
        np.testing.assert_allclose(f[:3], pursuer_policy(p, gm.lam_p, gm.r_p), rtol=1e-14)
        np.testing.assert_allclose(f[3:6], evader_policy(p, gm.lam_e, gm.r_e), rtol=1e-14)
        ref = np.sum(gm.q * d * d) + input_cost_at_policy(p, gm.lam_p, gm.r_p) - input_cost_at_policy(p, gm.lam_e,
                                                                                                       gm.r_e)
        assert f[6] == pytest.approx(ref, rel=1e-13)


def test_result_is_frozen_finite_and_reproducible(pe54):
    kw = {"T": T, "dt": T, "t_final": 20.0, "capture_radius": 0.25, "alpha": ALPHA, "episodes": 3}
    a = learn_online(pe54.game, pe54.xi_p0, pe54.xi_e0, rng=np.random.default_rng(7), **kw)
    b = learn_online(pe54.game, pe54.xi_p0, pe54.xi_e0, rng=np.random.default_rng(7), **kw)
    np.testing.assert_array_equal(a.weights, b.weights)
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.W = b.W
    for name in ("t", "xi_p", "xi_e", "v_p", "v_e", "weights", "td_residual", "reinforcement", "W", "t_capture"):
        arr = getattr(a, name)
        assert not arr.flags.writeable
        assert not np.any(np.isnan(arr))
    assert a.episode.max() == 2 and a.n_episodes == 3 and a.delta.shape == a.xi_p.shape
    assert np.all(a.t_capture[a.captured] <= a.t_end[a.captured])


def test_game_with_a_far_field_offset_gets_the_seventh_function():
    """r_p lam_p != r_e lam_e (pe-10-9): the far field has a beta |d| term, the basis adds |d| (1 - e)."""
    g = PursuitGame.from_weights(10.0, 9.0, [3.0] * 3, [0.1] * 3, [0.125] * 3)
    assert CriticBasis.for_game(g, 2.7).functions == BASIS_FUNCTIONS
    g2 = PursuitGame.from_weights(5.0, 4.0, [3.0, 2.0, 3.0], [0.1] * 3, [0.125] * 3)
    b2 = CriticBasis.for_game(g2, 2.7)
    assert b2.n_groups == 2 and b2.group_of_axis.tolist() == [0, 1, 0] and len(b2.labels) == 12


def test_bad_inputs_raise_named_errors(pe54, learned, exact):
    gm, xp, xe = pe54.game, pe54.xi_p0, pe54.xi_e0
    kw = {"T": T, "dt": T, "t_final": 1.0, "capture_radius": 0.25, "alpha": ALPHA}

    def call(**over):
        args = dict(kw, **over)
        return learn_online(args.pop("game", gm), args.pop("xi_p0", xp), args.pop("xi_e0", xe), **args)

    cases = [
        ({"T": 0.0}, ParameterError), ({"T": -0.01}, ParameterError), ({"alpha": 0.0}, ParameterError),
        ({"alpha": -1.0}, ParameterError), ({"T": float("nan")}, NotFiniteError),
        ({"alpha": float("nan")}, NotFiniteError), ({"dt": float("inf")}, NotFiniteError),
        ({"T": 0.015}, RateError), ({"xi_e0": [np.nan, 0, 0]}, NotFiniteError),
        ({"xi_e0": [0.1, 0, 0]}, GameError), ({"xi_e0": [1.0, 2.0]}, ShapeError),
        ({"W0": np.ones(5)}, ShapeError), ({"W0": [np.nan] + [0] * 5}, NotFiniteError),
        ({"W0": -np.eye(6)[0]}, ParameterError), ({"episodes": 2}, ParameterError),
        ({"episodes": 0}, ParameterError), ({"restart": (0.01, 1.0), "episodes": 2, "rng": np.random.default_rng(0)},
                                             ParameterError),
        ({"game": PursuitGame.from_weights(4.0, 5.0, [3] * 3, [0.1] * 3, [0.125] * 3)}, GameError),
        ({"capture_radius": 0.0}, ParameterError), ({"alpha": True}, ParameterError),
    ]
    for over, err in cases:
        with pytest.raises(err):
            call(**over)
    with pytest.raises(NotFiniteError):
        critic_gradient(learned.W, [np.nan, 0.0, 0.0], learned.basis)
    with pytest.raises(ShapeError):
        critic_gradient(learned.W, [1.0, 0.0], learned.basis)
    with pytest.raises(ParameterError):
        CriticBasis.for_game(gm, 2.7, functions=("d^2", "d^9"))
    with pytest.raises(ParameterError):
        critic_grad_rel_error(learned, ExactValue.of(10.0, 9.0, [3] * 3, [0.1] * 3, [0.125] * 3), 0.25)
    with pytest.raises(ParameterError):
        critic_grad_rel_error(learned, exact, 100.0)
    with pytest.raises(ParameterError):
        learned.td_rms(10 ** 6)
