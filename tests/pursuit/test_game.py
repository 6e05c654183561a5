"""The game (3.9)-(3.19): input cost (3.13) and its closed forms, Nash policies, Hamiltonian."""

from __future__ import annotations

import numpy as np
import pytest
from pursuit_cases import PE_5_4, PE_10_9, params
from scipy.integrate import quad

from uavgames.errors import NotFiniteError, NotPositiveDefiniteError, ParameterError, ShapeError
from uavgames.pursuit import (
    PursuitGame,
    diagonal_weights,
    evader_policy,
    hamiltonian,
    hji_residual,
    input_cost,
    input_cost_at_policy,
    pursuer_policy,
    relative_position,
)

RNG_SEED = 20240


def _u_quadrature(v: np.ndarray, lam: float, r: np.ndarray) -> float:
    """(3.13) by numerical quadrature, axis by axis: 2 r_j int_0^{v_j} atanh(u / lam) du."""
    return sum(2.0 * rj * quad(lambda u: np.arctanh(u / lam), 0.0, vj, epsabs=0.0, epsrel=1e-13, limit=200)[0]
               for vj, rj in zip(v, r))


@pytest.mark.parametrize("lam,r", [(5.0, [0.1, 0.1, 0.1]), (4.0, [0.125, 0.3, 2.0]), (0.7, [1.0, 0.01, 5.0])])
def test_input_cost_closed_form_matches_quadrature_of_3_13(lam, r):
    rng = np.random.default_rng(RNG_SEED)
    r = np.array(r)
    for x in [rng.uniform(-1, 1, 3), np.array([1e-6, -1e-3, 0.3]), np.array([0.999999, -0.9999, 0.0])]:
        v = lam * x
        expected = _u_quadrature(v, lam, r)
        assert input_cost(v, lam, np.diag(r)) == pytest.approx(expected, rel=1e-11, abs=1e-300)


def test_input_cost_at_the_bound_is_2_r_lam_log_2_and_even():
    r = np.array([0.1, 0.2, 0.3])
    assert input_cost(np.array([4.0, -4.0, 4.0]), 4.0, r) == pytest.approx(2 * 4.0 * np.log(2) * r.sum(), rel=1e-14)
    v = np.array([[1.0, -2.0, 3.0]])
    assert input_cost(v, 4.0, r) == pytest.approx(input_cost(-v, 4.0, r), rel=1e-15)
    assert input_cost(np.zeros(3), 4.0, r) == 0.0


def test_input_cost_gradient_is_2_R_atanh():
    """dU/dv_j = 2 r_j atanh(v_j / lam): the stationarity used for (3.16)."""
    lam, r = 5.0, np.array([0.1, 0.4, 1.5])
    v = np.array([1.3, -3.9, 0.2])
    h = 1e-6
    fd = [(input_cost(v + h * e, lam, r) - input_cost(v - h * e, lam, r)) / (2 * h) for e in np.eye(3)]
    np.testing.assert_allclose(fd, 2 * r * np.arctanh(v / lam), rtol=1e-8)


@pytest.mark.parametrize("who,lam,R", [("p", 5.0, 0.1), ("e", 4.0, 0.125)])
def test_corrected_3_60_equals_U_of_the_policy_and_the_seed_form_does_not(who, lam, R):
    """(3.60) corrected: U(v*) = lam p tanh(s) - 2 r lam log cosh(s), s = p / 2r (seed-notes P1)."""
    rng = np.random.default_rng(RNG_SEED)
    r = np.full(3, R)
    grad = rng.normal(scale=2.0, size=(50, 3))
    policy = pursuer_policy if who == "p" else evader_policy
    v = policy(grad, lam, r)
    np.testing.assert_allclose(input_cost_at_policy(grad, lam, r), input_cost(v, lam, r), rtol=1e-12)
    seed_3_60 = np.sum(lam * grad * np.tanh(v) - 2.0 * lam * r * np.log(np.cosh(v)), axis=-1)
    assert np.max(np.abs(seed_3_60 - input_cost(v, lam, r))) > 1.0  # tanh(v*) as printed is a different quantity


@pytest.mark.parametrize("game", [PE_5_4, PE_10_9], ids=["pe-5-4", "pe-10-9"])
def test_policies_are_the_stationary_saddle_point_of_the_hamiltonian(game):
    """(3.17) minimises H over v_p, (3.18) maximises it over v_e: same sign, both along -grad."""
    rng = np.random.default_rng(RNG_SEED)
    lam_p, lam_e, _, R_p, R_e = params(game)
    delta = rng.normal(size=(20, 3))
    grad = rng.normal(scale=0.15, size=(20, 3))  # |p / 2r| ~ 1: the policies are not saturated
    vp, ve = pursuer_policy(grad, lam_p, R_p), evader_policy(grad, lam_e, R_e)
    assert np.all(np.sign(vp) == -np.sign(grad)) and np.all(np.sign(ve) == -np.sign(grad))
    H = hamiltonian(delta, grad, vp, ve, *params(game))
    h = 1e-6
    for e in np.eye(3):
        dHp = (hamiltonian(delta, grad, vp + h * e, ve, *params(game))
               - hamiltonian(delta, grad, vp - h * e, ve, *params(game))) / (2 * h)
        dHe = (hamiltonian(delta, grad, vp, ve + h * e, *params(game))
               - hamiltonian(delta, grad, vp, ve - h * e, *params(game))) / (2 * h)
        assert np.max(np.abs(dHp)) < 1e-6 * (1 + np.max(np.abs(grad)))
        assert np.max(np.abs(dHe)) < 1e-6 * (1 + np.max(np.abs(grad)))
    for _ in range(20):  # saddle: H(v_p*, v_e) <= H(v_p*, v_e*) <= H(v_p, v_e*)
        other_p = lam_p * rng.uniform(-1, 1, size=(20, 3))
        other_e = lam_e * rng.uniform(-1, 1, size=(20, 3))
        assert np.all(hamiltonian(delta, grad, other_p, ve, *params(game)) >= H - 1e-12 * np.abs(H))
        assert np.all(hamiltonian(delta, grad, vp, other_e, *params(game)) <= H + 1e-12 * np.abs(H))


def test_opposite_signs_are_not_a_saddle_point():
    """The evader's stationarity has the same sign as the pursuer's; flipping it breaks the saddle."""
    lam_p, lam_e, _, R_p, R_e = params(PE_5_4)
    grad = np.array([[1.0, -2.0, 0.5]])
    delta = np.zeros((1, 3))
    vp = pursuer_policy(grad, lam_p, R_p)
    ve_flipped = -evader_policy(grad, lam_e, R_e)
    ve = evader_policy(grad, lam_e, R_e)
    assert hamiltonian(delta, grad, vp, ve, *params(PE_5_4)) > hamiltonian(delta, grad, vp, ve_flipped,
                                                                           *params(PE_5_4))


def test_hji_residual_is_the_hamiltonian_at_the_policies():
    rng = np.random.default_rng(RNG_SEED)
    lam_p, lam_e, _, R_p, R_e = params(PE_5_4)
    delta, grad = rng.normal(size=(7, 3)), rng.normal(size=(7, 3))
    H = hamiltonian(delta, grad, pursuer_policy(grad, lam_p, R_p), evader_policy(grad, lam_e, R_e), *params(PE_5_4))
    np.testing.assert_allclose(hji_residual(delta, grad, *params(PE_5_4)), H, rtol=1e-13)
    rel = hji_residual(delta, grad, *params(PE_5_4), relative=True)
    assert np.all(np.abs(rel) <= 1.0)


def test_batched_over_leading_axes():
    rng = np.random.default_rng(RNG_SEED)
    delta, grad = rng.normal(size=(2, 4, 5, 3)), rng.normal(size=(2, 4, 5, 3))
    out = hji_residual(delta, grad, *params(PE_5_4))
    assert out.shape == (2, 4, 5)
    np.testing.assert_allclose(out[1, 2], hji_residual(delta[1, 2], grad[1, 2], *params(PE_5_4)), rtol=1e-15)


def test_relative_position():
    np.testing.assert_array_equal(relative_position([[1.0, 2.0, 3.0]], [[0.5, 2.0, -1.0]]), [[0.5, 0.0, 4.0]])
    with pytest.raises(ShapeError):
        relative_position(np.zeros((2, 3)), np.zeros((3, 3)))
    with pytest.raises(NotFiniteError):
        relative_position([np.nan, 0.0, 0.0], [0.0, 0.0, 0.0])


def test_weights_vector_or_diagonal_matrix_and_named_errors():
    np.testing.assert_array_equal(diagonal_weights(3 * np.eye(3), "Q"), [3.0, 3.0, 3.0])
    np.testing.assert_array_equal(diagonal_weights([1.0, 2.0], "Q"), [1.0, 2.0])
    with pytest.raises(ParameterError, match="diagonal"):
        diagonal_weights(np.array([[1.0, 0.1], [0.1, 1.0]]), "R_p")
    with pytest.raises(NotPositiveDefiniteError):
        diagonal_weights([1.0, -0.1, 1.0], "R_e")
    with pytest.raises(NotPositiveDefiniteError):
        diagonal_weights(np.diag([1.0, 0.0]), "Q")
    with pytest.raises(ShapeError):
        diagonal_weights(np.ones((2, 3)), "Q")
    with pytest.raises(NotFiniteError):
        diagonal_weights([1.0, np.nan], "Q")
    with pytest.raises(ShapeError):
        PursuitGame.from_weights(5.0, 4.0, np.ones(3), np.ones(2), np.ones(3))
    with pytest.raises(ParameterError):
        PursuitGame.from_weights(-5.0, 4.0, np.ones(3), np.ones(3), np.ones(3))
    with pytest.raises(ParameterError):
        PursuitGame.from_weights(5.0, np.inf, np.ones(3), np.ones(3), np.ones(3))


def test_input_cost_outside_the_bound_is_an_error():
    with pytest.raises(ParameterError, match="lambda"):
        input_cost(np.array([5.1, 0.0, 0.0]), 5.0, np.ones(3))
    with pytest.raises(ShapeError):
        input_cost(np.zeros(2), 5.0, np.ones(3))
