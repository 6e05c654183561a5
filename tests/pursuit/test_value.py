"""The exact value: scalar HJI root, V by quadrature, gradient, HJI residual, existence conditions."""

from __future__ import annotations

import numpy as np
import pytest
from pursuit_cases import PE_5_4, PE_10_8, PE_10_9, log_cosh_oracle, params
from scipy.integrate import quad
from scipy.optimize import brentq

from uavgames.errors import GameError, NotFiniteError, ParameterError, ShapeError
from uavgames.pursuit import (
    ExactValue,
    exact_value,
    exact_value_gradient,
    hji_residual,
    hji_scalar,
    input_cost,
    nash_velocities,
    theorem2_conditions,
)

RNG_SEED = 7
SEEDS = {"pe-5-4": PE_5_4, "pe-10-9": PE_10_9, "pe-10-8": PE_10_8}
#: seed-like games and ones that stress the solver: r_e < r_p (the seed's condition fails but the value
#: exists), near the borderline lambda_p / r_p = lambda_e / r_e, widely different weights per axis.
OTHER = {
    "re<rp": {"lam_p": 5.0, "lam_e": 4.0, "Q": np.ones(3), "R_p": np.full(3, 0.1), "R_e": np.full(3, 0.09)},
    "near-borderline": {"lam_p": 5.0, "lam_e": 4.0, "Q": [3.0], "R_p": [0.1], "R_e": [0.0801]},
    "mixed-axes": {"lam_p": 2.0, "lam_e": 1.0, "Q": [0.5, 3.0, 10.0], "R_p": [1.0, 0.01, 0.1], "R_e": [0.6, 2.0, 0.1]},
}
GAMES = {**SEEDS, **OTHER}


def _independent_p(s: float, lam_p, lam_e, q, rp, re) -> float:
    """Root of q s^2 = G(p) by scipy's brentq on log cosh written out here."""
    c = q * s * s
    if c == 0.0:
        return 0.0

    def G(x):
        return 2 * rp * lam_p * float(log_cosh_oracle(x / (2 * rp))) - 2 * re * lam_e * float(log_cosh_oracle(x / (2 * re)))

    hi = 1.0
    while G(hi) < c:
        hi *= 2.0
    return brentq(lambda x: G(x) - c, 0.0, hi, xtol=1e-300, rtol=1e-15)


@pytest.mark.parametrize("name", GAMES)
def test_hji_residual_at_the_exact_gradient_is_zero(name):
    game = GAMES[name]
    n = np.size(game["Q"]) if np.ndim(game["Q"]) == 1 else len(game["Q"])
    rng = np.random.default_rng(RNG_SEED)
    delta = rng.normal(size=(300, n)) * np.exp(rng.uniform(-8, 3, size=(300, 1)))
    grad = exact_value_gradient(delta, *params(game))
    res = hji_residual(delta, grad, *params(game), relative=True)
    assert np.max(np.abs(res)) < 1e-10


@pytest.mark.parametrize("name", ["pe-5-4", "pe-10-9", "mixed-axes"])
def test_gradient_agrees_with_finite_differences_of_V(name):
    game = GAMES[name]
    rng = np.random.default_rng(RNG_SEED)
    delta = rng.normal(size=(40, 3)) * np.exp(rng.uniform(-3, 2, size=(40, 1)))
    grad = exact_value_gradient(delta, *params(game))
    for j, e in enumerate(np.eye(3)):
        h = 1e-5 * np.maximum(1.0, np.abs(delta[:, j]))[:, None]
        fd = (exact_value(delta + h * e, *params(game)) - exact_value(delta - h * e, *params(game))) / (2 * h[:, 0])
        np.testing.assert_allclose(fd, grad[:, j], rtol=1e-7, atol=1e-9 * np.max(np.abs(grad)))


@pytest.mark.parametrize("name", ["pe-5-4", "pe-10-9", "near-borderline", "mixed-axes"])
def test_value_matches_quadrature_of_an_independent_gradient(name):
    """V_j(s) = int_0^s p(u) du by scipy quad, p from brentq written in this test."""
    game = GAMES[name]
    q, rp, re = (np.diag(np.atleast_2d(np.asarray(game[k], float))) if np.ndim(game[k]) == 2 else np.asarray(
        game[k], float) for k in ("Q", "R_p", "R_e"))
    ev = ExactValue.of(*params(game))
    for s in [1e-4, 0.05, 0.7, 3.0, 25.0]:
        delta = np.full(q.size, s)
        mine = ev.axis_values(delta)
        for j in range(q.size):
            ref = quad(_independent_p, 0.0, s, args=(game["lam_p"], game["lam_e"], q[j], rp[j], re[j]),
                       epsabs=0.0, epsrel=1e-13, limit=400)[0]
            assert mine[j] == pytest.approx(ref, rel=1e-11)


def test_closed_form_for_equal_weights_matches_the_newton_root():
    game_eq = {"lam_p": 5.0, "lam_e": 4.0, "Q": np.full(3, 3.0), "R_p": np.full(3, 0.1), "R_e": np.full(3, 0.1)}
    ev = ExactValue.of(*params(game_eq))
    s = np.geomspace(1e-7, 1e3, 40)
    p_closed = ev.gradient(np.stack([s, -s, s], axis=1))
    p_ref = np.array([_independent_p(x, 5.0, 4.0, 3.0, 0.1, 0.1) for x in s])
    np.testing.assert_allclose(p_closed[:, 0], p_ref, rtol=1e-13)
    np.testing.assert_allclose(p_closed[:, 1], -p_ref, rtol=1e-13)


def test_value_shape_symmetry_and_growth():
    ev = ExactValue.of(*params(PE_5_4))
    rng = np.random.default_rng(RNG_SEED)
    d = rng.normal(size=(2, 3, 4, 3))
    assert ev.gradient(d).shape == d.shape and ev.value(d).shape == (2, 3, 4)
    np.testing.assert_allclose(ev.value(-d), ev.value(d), rtol=1e-15)
    np.testing.assert_allclose(ev.gradient(-d), -ev.gradient(d), rtol=1e-15)
    assert np.all(ev.value(d) > 0) and ev.value(np.zeros(3)) == 0.0
    # near 0: V = sqrt(q / c2) |d|^2 / 2 with c2 = (lam_p/r_p - lam_e/r_e) / 4; far: V ~ q |d|^3 / (3 (lam_p - lam_e))
    c2 = (5.0 / 0.1 - 4.0 / 0.125) / 4.0
    assert ev.axis_values(np.full(3, 1e-4))[0] == pytest.approx(0.5 * np.sqrt(3.0 / c2) * 1e-8, rel=1e-6)
    assert ev.axis_values(np.full(3, 1e3))[0] == pytest.approx(3.0 * 1e9 / 3.0, rel=1e-6)


def test_nash_velocities_close_the_distance_on_every_axis():
    rng = np.random.default_rng(RNG_SEED)
    d = rng.normal(size=(100, 3)) * 5
    vp, ve = nash_velocities(d, *params(PE_10_9))
    rate = vp - ve
    assert np.all(np.sign(rate) == -np.sign(d))
    assert np.all(np.abs(vp) <= 10.0) and np.all(np.abs(ve) <= 9.0)


def test_theorem2_weight_condition_is_sufficient_not_necessary():
    """r_e < r_p with r_e / r_p > lambda_e / lambda_p: the seed's condition fails, the value exists."""
    cond = theorem2_conditions(*params(OTHER["re<rp"]))
    assert cond.holds and not cond.seed_holds and not np.any(cond.seed_weights)
    d = np.array([[0.3, -1.0, 2.0]])
    assert np.abs(hji_residual(d, exact_value_gradient(d, *params(OTHER["re<rp"])), *params(OTHER["re<rp"]),
                               relative=True)).max() < 1e-12


def test_seed_claim_U_p_at_least_U_e_fails_for_pe_10_9_yet_V_decreases():
    """Theorem 2's proof: 'lambda_p > lambda_e implies U(v_p*) >= U(v_e*)' (seed-notes P4)."""
    ev = ExactValue.of(*params(PE_10_9))
    d = np.array([[20.0, 20.0, 20.0]])
    vp, ve = ev.velocities(d)
    Up, Ue = input_cost(vp, 10.0, PE_10_9["R_p"]), input_cost(ve, 9.0, PE_10_9["R_e"])
    assert Up[0] < Ue[0]  # limits 2 r_p lam_p log 2 = 1.386 vs 2 r_e lam_e log 2 = 1.560 per axis
    dVdt = np.sum(ev.gradient(d) * (vp - ve))
    assert dVdt < 0.0


@pytest.mark.parametrize("lam_p,lam_e", [(4.0, 5.0), (4.0, 4.0)])
def test_pursuer_not_faster_is_a_game_error(lam_p, lam_e):
    game = dict(PE_5_4, lam_p=lam_p, lam_e=lam_e)
    with pytest.raises(GameError, match="lambda_p .* <= lambda_e"):
        exact_value_gradient(np.ones(3), *params(game))
    # why: G(p) is bounded above, so q delta^2 = G(p) has no root far from the evader
    p = np.geomspace(1e-3, 1e4, 2000)
    G = hji_scalar(p, lam_p, lam_e, 0.1, 0.125)
    assert np.max(G) < 3.0 * 2.0 ** 2


@pytest.mark.parametrize("r_e", [0.05, 0.08])
def test_weights_below_the_exact_condition_are_a_game_error(r_e):
    """lambda_p / r_p = 50; r_e = 0.08 gives equality, 0.05 gives G < 0 near p = 0."""
    game = dict(PE_5_4, R_e=np.diag([0.125, r_e, 0.125]))
    with pytest.raises(GameError, match="axis 1: lambda_p/r_p"):
        exact_value(np.ones(3), *params(game))
    cond = theorem2_conditions(*params(game))
    assert cond.speed and not cond.holds and list(cond.value_weights) == [True, False, True]
    if r_e < 0.08:
        assert hji_scalar(0.01, 5.0, 4.0, 0.1, r_e) < 0.0


def test_bad_inputs_are_named_errors():
    ev = ExactValue.of(*params(PE_5_4))
    with pytest.raises(NotFiniteError):
        ev.gradient([np.nan, 0.0, 1.0])
    with pytest.raises(ShapeError):
        ev.value(np.ones(2))
    with pytest.raises(NotFiniteError, match="overflows"):
        ev.gradient([1e200, 0.0, 0.0])
    with pytest.raises(ParameterError):
        exact_value(np.ones(3), 5.0, 4.0, np.array([[3.0, 1.0, 0], [1.0, 3.0, 0], [0, 0, 3.0]]), 0.1 * np.ones(3),
                    0.125 * np.ones(3))


def test_root_converges_where_newton_flips_between_neighbouring_floats():
    """r_e < r_p: at q delta^2 ~ 1e-2 the rounding noise of G = term_p - term_e made the safeguarded
    Newton flip between two floats (ConvergenceError); the gradient there solves the HJI."""
    from uavgames.pursuit.game import hji_residual
    from uavgames.pursuit.value import ExactValue

    args = (5.0, 4.0, [2.0] * 3, [0.1] * 3, [0.09] * 3)
    ev = ExactValue.of(*args)
    rng = np.random.default_rng(0)
    d = np.vstack([[0.0, -0.08157998742322015, 0.0],
                   rng.normal(size=(5000, 3)) * np.exp(rng.uniform(-8, 3, size=(5000, 1)))])
    g = ev.gradient(d)
    assert np.all(np.isfinite(g))
    assert np.max(np.abs(hji_residual(d, g, *args, relative=True))) <= 1e-10
