"""Batched kinematic simulation: capture time against an independent integration, exits, errors."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from pursuit_cases import CAPTURE_RADIUS, DELTA0, PE_5_4, PE_10_8, PE_10_9, log_cosh_oracle, params
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from uavgames.errors import BudgetError, GameError, NotFiniteError, ParameterError, ShapeError
from uavgames.pursuit import ExactValue, GameExit, kinematic, nash_policies, simulate_kinematic

SEEDS = {"pe-5-4": PE_5_4, "pe-10-9": PE_10_9, "pe-10-8": PE_10_8}


def _oracle_capture_time(game: dict, delta0: np.ndarray, radius: float) -> float:
    """Capture time from the per-axis closed loop written in p = dV/d delta.

    Along the Nash play delta_j' = -G_j'(p_j) and p_j' = (2 q_j delta_j / G_j'(p_j)) delta_j', so
    p_j' = -2 sign(p_j) sqrt(q_j G_j(p_j)), with delta_j = sign(p_j) sqrt(G_j(p_j) / q_j): no root finding.
    """
    lam_p, lam_e = game["lam_p"], game["lam_e"]
    q, rp, re = (np.diag(game[k]) for k in ("Q", "R_p", "R_e"))

    def G(p):
        return 2 * rp * lam_p * log_cosh_oracle(p / (2 * rp)) - 2 * re * lam_e * log_cosh_oracle(p / (2 * re))

    def rhs(t, p):
        return -2.0 * np.sign(p) * np.sqrt(q * np.maximum(G(p), 0.0))

    def event(t, p):
        return np.sum(np.maximum(G(p), 0.0) / q) - radius ** 2

    event.terminal = True
    p0 = np.array([np.sign(d) * brentq(lambda x, j=j, d=d: G(np.full(3, x))[j] - q[j] * d * d, 0.0, 1e4, xtol=1e-300,
                                        rtol=1e-15) for j, d in enumerate(delta0)])
    sol = solve_ivp(rhs, (0.0, 100.0), p0, method="DOP853", rtol=1e-12, atol=1e-14, events=event)
    return float(sol.t_events[0][0])


@pytest.mark.parametrize("name", list(SEEDS))
def test_capture_time_agrees_with_an_independent_integration(name):
    game = SEEDS[name]
    starts = np.array([DELTA0, [0.4, -0.1, 0.2], [6.0, 1.0, -4.0]])
    ev = ExactValue.of(*params(game))
    res = simulate_kinematic(starts, ev.velocities, None, 0.01, 20.0, capture_radius=CAPTURE_RADIUS)
    assert all(e is GameExit.CAPTURED for e in res.exit_reason)
    for i, d0 in enumerate(starts):
        ref = _oracle_capture_time(game, d0, CAPTURE_RADIUS)
        assert res.t_capture[i] == pytest.approx(ref, rel=1e-6)
        assert np.linalg.norm(res.xi_p_end[i] - res.xi_e_end[i]) == pytest.approx(CAPTURE_RADIUS, rel=1e-12)
    np.testing.assert_allclose(res.min_distance, CAPTURE_RADIUS, rtol=1e-12)


def test_separate_policies_positions_form_and_batch_agree():
    pp, pe = nash_policies(*params(PE_5_4))
    xi_e0 = np.array([[3.0, -2.0, 1.0], [10.0, 10.0, 10.0]])
    xi_p0 = xi_e0 + np.array([DELTA0, [1.0, 1.0, 1.0]])
    a = simulate_kinematic((xi_p0, xi_e0), pp, pe, 0.01, 5.0, capture_radius=CAPTURE_RADIUS)
    b = simulate_kinematic(xi_p0 - xi_e0, pp, pe, 0.01, 5.0, capture_radius=CAPTURE_RADIUS)
    one = simulate_kinematic(DELTA0[None], pp, pe, 0.01, 5.0, capture_radius=CAPTURE_RADIUS)
    np.testing.assert_allclose(a.t_capture, b.t_capture, rtol=1e-13)
    assert one.t_capture[0] == pytest.approx(a.t_capture[0], rel=1e-13)
    np.testing.assert_allclose(a.xi_p_end - a.xi_e_end, b.xi_p_end - b.xi_e_end, atol=1e-12)
    assert a.xi_p.shape == a.v_p.shape == (a.t.size, 2, 3)


def test_documented_initial_condition_capture_times():
    """Pursuer at 0, evader at (3, -2, 1) m: capture times of the seed's examples (numbers in seed-notes P7)."""
    times = {}
    for name, game in SEEDS.items():
        ev = ExactValue.of(*params(game))
        res = simulate_kinematic(DELTA0, ev.velocities, None, 0.005, 10.0, capture_radius=CAPTURE_RADIUS)
        times[name] = res.t_capture[0]
    assert times["pe-5-4"] == pytest.approx(2.7253366, abs=1e-6)
    assert times["pe-10-9"] > times["pe-10-8"]


def test_time_limit_and_divergence_exits_and_frozen_result():
    def chase(d):
        return -2.0 * np.sign(d)

    def flee(d):
        return -np.array([1.0, 5.0, 1.0]) * np.sign(d)  # faster than the pursuer along y (game 2)

    def broken(d):
        v = -np.sign(d)
        v[d[:, 0] < 0.5] = np.nan  # game 1 reaches this
        return v

    starts = np.array([[5.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0]])
    res = simulate_kinematic(starts, chase, flee, 0.01, 2.0, capture_radius=0.1, max_distance=6.0)
    assert res.exit_reason[0] is GameExit.TIME_LIMIT and res.t_capture[0] == np.inf
    assert res.exit_reason[1] is GameExit.CAPTURED
    assert res.exit_reason[2] is GameExit.DIVERGED and res.t_end[2] == pytest.approx(4 / 3, abs=0.011)
    res2 = simulate_kinematic(starts[:2], broken, lambda d: 0.0 * d, 0.01, 2.0, capture_radius=0.1)
    assert res2.exit_reason[1] is GameExit.DIVERGED and np.all(np.isfinite(res2.xi_p))
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.dt = 1.0
    with pytest.raises(ValueError):
        res.xi_p[0, 0, 0] = 1.0


def test_bad_inputs_are_named_errors():
    pp, pe = nash_policies(*params(PE_5_4))
    with pytest.raises(GameError, match="starts captured"):
        simulate_kinematic(np.array([[0.1, 0.1, 0.0]]), pp, pe, 0.01, 1.0, capture_radius=CAPTURE_RADIUS)
    with pytest.raises(NotFiniteError):
        simulate_kinematic(np.array([[np.nan, 1.0, 0.0]]), pp, pe, 0.01, 1.0, capture_radius=CAPTURE_RADIUS)
    with pytest.raises(ShapeError):
        simulate_kinematic((np.ones((2, 3)), np.ones((3, 3))), pp, pe, 0.01, 1.0, capture_radius=CAPTURE_RADIUS)
    for kw in ({"dt": 0.0}, {"dt": np.nan}, {"t_final": -1.0}):
        args = {"dt": 0.01, "t_final": 1.0} | kw
        with pytest.raises(ParameterError):
            simulate_kinematic(DELTA0, pp, pe, args["dt"], args["t_final"], capture_radius=CAPTURE_RADIUS)
    with pytest.raises(ParameterError):
        simulate_kinematic(DELTA0, pp, pe, 0.01, 1.0, capture_radius=0.0)
    with pytest.raises(BudgetError):
        simulate_kinematic(np.ones((10_000, 3)), pp, pe, 1e-3, 1e3, capture_radius=CAPTURE_RADIUS)


def test_budget_constant_is_documented():
    assert kinematic.MAX_STORED_BYTES == 2 ** 30
