"""simulate_kinematic against closed forms (issue 13: mutation survivors of pursuit.kinematic).

Policies whose closed loop RK4 integrates exactly (constant velocities) or whose RK4 step is a
known polynomial (``v_p = -k delta``: one step of length s maps delta to ``P(-k s) delta`` with
``P(z) = 1 + z + z^2/2 + z^3/6 + z^4/24``) give every stored sample, event time and exit by hand."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from uavgames.pursuit import GameExit, simulate_kinematic


def _P(z):
    return 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24


def _const(c):
    c = np.asarray(c, float)
    return lambda d: np.broadcast_to(c, d.shape).copy()


def test_constant_velocities_every_sample_by_hand():
    """Time limit: straight lines, samples every 3 steps and at t_final (last step shortened)."""
    xp0, xe0 = np.array([[0.0, 0.0], [1.0, 1.0]]), np.array([[10.0, 0.0], [1.0, 9.0]])
    cp, ce = np.array([1.0, 0.5]), np.array([0.25, 0.0])
    res = simulate_kinematic((xp0, xe0), _const(cp), _const(ce), 0.1, 1.05, capture_radius=0.5, sample_every=3)
    # 11 steps: 0.1 ... 1.0 and a last one of 0.05; samples at steps 3, 6, 9 and 11
    np.testing.assert_allclose(res.t, [0.0, 0.3, 0.6, 0.9, 1.05], rtol=0, atol=1e-15)
    assert res.t[-1] == 1.05
    for k, t in enumerate(res.t):
        np.testing.assert_allclose(res.xi_p[k], xp0 + cp * t, rtol=0, atol=1e-13)
        np.testing.assert_allclose(res.xi_e[k], xe0 + ce * t, rtol=0, atol=1e-13)
        np.testing.assert_array_equal(res.v_p[k], np.broadcast_to(cp, (2, 2)))
        np.testing.assert_array_equal(res.v_e[k], np.broadcast_to(ce, (2, 2)))
    assert res.exit_reason == (GameExit.TIME_LIMIT, GameExit.TIME_LIMIT)
    assert not res.captured.any() and res.captured.dtype == bool
    np.testing.assert_array_equal(res.t_capture, np.inf)
    np.testing.assert_array_equal(res.t_end, 1.05)
    np.testing.assert_allclose(res.xi_p_end, xp0 + cp * 1.05, atol=1e-13)
    np.testing.assert_allclose(res.xi_e_end, xe0 + ce * 1.05, atol=1e-13)
    # closest approach over the steps: game 0 closes in (distance 10 - 0.75 t along x, 0.5 t along y);
    # game 1 starts at distance 8 and its distance first shrinks, the minimum over the step times
    dist = lambda g, t: np.linalg.norm((xp0[g] + cp * t) - (xe0[g] + ce * t))  # noqa: E731
    steps = np.r_[np.arange(11) * 0.1, 1.05]
    for g in range(2):
        assert res.min_distance[g] == pytest.approx(min(dist(g, t) for t in steps), rel=1e-13)
    assert res.capture_radius == 0.5 and res.dt == 0.1
    np.testing.assert_array_equal(res.delta, res.xi_p - res.xi_e)


def test_every_step_is_stored_by_default():
    res = simulate_kinematic(np.array([[5.0]]), _const([0.0]), _const([1.0]), 0.25, 1.0, capture_radius=0.5)
    np.testing.assert_allclose(res.t, [0.0, 0.25, 0.5, 0.75, 1.0], atol=1e-15)
    np.testing.assert_allclose(res.xi_e[:, 0, 0], res.t, atol=1e-15)
    assert res.xi_p.shape == (5, 1, 1)


def test_linear_pursuit_event_time_is_the_rk4_crossing_by_hand():
    """v_p = -k delta, evader still: within a step |delta| = |delta_k| P(-k theta h); the event is
    its root, found here by brentq on the polynomial, not by the code's Illinois iteration."""
    k, h, r = 1.0, 0.5, 0.3
    d0 = np.array([[2.0, 0.0], [0.0, -3.0], [1.2, 1.6]])  # |delta0| = 2, 3, 2: two games cross in one step
    res = simulate_kinematic(d0, lambda d: -k * d, lambda d: 0.0 * d, h, 10.0, capture_radius=r)
    assert res.exit_reason == (GameExit.CAPTURED,) * 3 and res.captured.all()
    for g in range(3):
        n0 = np.linalg.norm(d0[g])
        # step index of the crossing and |delta| at its start: RK4 multiplies by P(-k h) per step
        j = 0
        while n0 * _P(-k * h) ** (j + 1) > r:
            j += 1
        start = n0 * _P(-k * h) ** j
        theta = brentq(lambda th: start * _P(-k * th * h) - r, 0.0, 1.0, xtol=1e-16, rtol=1e-15)
        t_cap = (j + theta) * h
        assert res.t_capture[g] == pytest.approx(t_cap, rel=1e-13, abs=1e-13)
        assert res.t_end[g] == res.t_capture[g]
        end = res.xi_p_end[g] - res.xi_e_end[g]
        assert np.linalg.norm(end) == pytest.approx(r, rel=1e-12)
        np.testing.assert_allclose(end / r, d0[g] / n0, atol=1e-12)  # along the start direction
        assert res.min_distance[g] == pytest.approx(r, rel=1e-12)
        # the last sample is the event state; velocities are zero once the game is over
        np.testing.assert_allclose(res.xi_p[-1, g], res.xi_p_end[g], rtol=0, atol=0)
    # samples stop at the end of the step in which the last game was captured
    last = max(np.ceil(t / h) for t in res.t_capture) * h
    np.testing.assert_allclose(res.t[-1], last, rtol=0, atol=1e-15)
    np.testing.assert_allclose(res.t, np.arange(res.t.size) * h, rtol=0, atol=1e-15)


def test_games_end_one_by_one_and_stay_frozen():
    """Game 0 is captured at a known time, game 1 diverges past max_distance, game 2 runs to
    t_final; after its end each game keeps its end state and reports zero velocity."""
    xp0 = np.array([[0.0], [0.0], [0.0]])
    xe0 = np.array([[2.0], [5.0], [-8.0]])

    def pp(d):  # the pursuer runs at 1 m/s toward an evader ahead of it (+x), and waits otherwise
        return (d < 0).astype(float)

    # the evaders stand still except game 1's, which flees at 3 m/s

    def pe(d):
        v = np.zeros_like(d)
        v[(d[:, 0] > -12.0) & (d[:, 0] < -4.5)] = 3.0  # delta = xp - xe: only game 1's is ever in there
        return v

    res = simulate_kinematic((xp0, xe0), pp, pe, 0.25, 4.0, capture_radius=0.5, max_distance=9.9)
    assert res.exit_reason == (GameExit.CAPTURED, GameExit.DIVERGED, GameExit.TIME_LIMIT)
    assert res.t_capture[0] == pytest.approx(1.5, abs=1e-12)  # 2 - t = 0.5
    assert res.xi_p_end[0, 0] == pytest.approx(1.5, abs=1e-12)
    # game 1: |delta| = 5 + 2 t > 9.9 first in the step ending at 2.5 s; it is frozen at 2.25 s
    assert res.t_end[1] == 2.25 and res.t_capture[1] == np.inf
    assert res.xi_p_end[1, 0] == pytest.approx(2.25, abs=1e-12)
    assert res.xi_e_end[1, 0] == pytest.approx(5.0 + 3 * 2.25, abs=1e-12)
    assert res.t_end[2] == 4.0 and res.xi_p_end[2, 0] == 0.0 and res.xi_e_end[2, 0] == -8.0
    np.testing.assert_array_equal(res.captured, [True, False, False])
    np.testing.assert_allclose(res.t, np.arange(17) * 0.25, atol=1e-15)
    for k, t in enumerate(res.t):
        if t > 1.5:
            assert res.xi_p[k, 0, 0] == res.xi_p_end[0, 0] and res.v_p[k, 0, 0] == 0.0
        if t > 2.25:
            assert res.xi_e[k, 1, 0] == res.xi_e_end[1, 0] and res.v_e[k, 1, 0] == 0.0
        else:
            assert res.v_e[k, 1, 0] == 3.0
        assert res.v_p[k, 2, 0] == 0.0 and res.xi_p[k, 2, 0] == 0.0
    assert res.min_distance[0] == pytest.approx(0.5, abs=1e-12)
    assert res.min_distance[1] == pytest.approx(5.0, abs=1e-12)
    assert res.min_distance[2] == 8.0


def test_a_policy_that_fails_ends_its_game_only_and_never_sees_nan():
    """A policy returning NaN ends that game as DIVERGED at the last finite state; the policies are
    only ever called with finite float64 deltas (NaN stages are replaced before the call)."""
    seen = []

    def pp(d):
        seen.append((d.dtype, bool(np.all(np.isfinite(d)))))
        v = np.ones_like(d)
        v[d[:, 0] > -1.0] = np.nan  # game 0 reaches delta > -1 (it starts at -3 and closes at 1 m/s)
        return v

    xp0, xe0 = np.array([[0.0], [0.0]]), np.array([[3.0], [50.0]])
    res = simulate_kinematic((xp0, xe0), pp, lambda d: 0.0 * d, 0.5, 4.0, capture_radius=0.1)
    assert res.exit_reason == (GameExit.DIVERGED, GameExit.TIME_LIMIT)
    assert all(dt == np.float64 and fin for dt, fin in seen)
    # delta = -3 + t: the step from 2 s has a stage at delta = -0.75: frozen at 2 s (that step from
    # 1.5 s ends with its last stage at delta = -1 exactly, which the policy still accepts)
    assert res.t_end[0] == 2.0
    assert res.xi_p_end[0, 0] == pytest.approx(2.0, abs=1e-12)
    assert np.all(np.isfinite(res.xi_p)) and np.all(np.isfinite(res.v_p))
    assert res.t_end[1] == 4.0 and res.xi_p_end[1, 0] == pytest.approx(4.0, abs=1e-12)


def test_a_policy_failing_at_a_sample_point_ends_the_game_there():
    """NaN at a stored state (the sample call after step 1, not inside a step): the game ends at
    that sample time, with the sample stored and a zero velocity."""
    calls = []

    def pp(d):
        calls.append(d.copy())
        v = np.ones_like(d)
        if len(calls) == 6:  # 1: start; 2-5: the RK4 stages of step 1; 6: the sample at t = 1
            v[:] = np.nan
        return v

    res = simulate_kinematic((np.array([[0.0]]), np.array([[3.0]])), pp, lambda d: 0.0 * d, 1.0, 3.0,
                             capture_radius=0.1)
    assert res.exit_reason == (GameExit.DIVERGED,)
    assert res.t_end[0] == 1.0 and len(calls) == 6
    np.testing.assert_allclose(res.t, [0.0, 1.0], atol=0)
    assert res.v_p[-1, 0, 0] == 0.0 and res.v_p[0, 0, 0] == 1.0
    assert res.xi_p[-1, 0, 0] == pytest.approx(1.0, abs=1e-12)


def _rk4_crossing(policy, d, h, r):
    """Time at which |delta| of classical RK4 on delta' = policy(delta) (evader still) reaches r."""
    def step(x, s):
        f = lambda y: policy(y[None])[0]  # noqa: E731
        k1 = f(x)
        k2 = f(x + s / 2 * k1)
        k3 = f(x + s / 2 * k2)
        k4 = f(x + s * k3)
        return x + s / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

    t = 0.0
    while np.linalg.norm(step(d, h)) > r:
        d, t = step(d, h), t + h
    theta = brentq(lambda th: np.linalg.norm(step(d, th * h)) - r, 0.0, 1.0, xtol=1e-16, rtol=1e-15)
    return t + theta * h


def test_event_location_converges_superlinearly():
    """Illinois regula falsi (order ~1.44) reaches 4 eps from the bracket [0, 1] in about 8 trial
    steps here; plain regula falsi keeps one end fixed and needs dozens.  Both sides are tried:
    v_p = -delta gives a convex |delta|(theta) (the end a sticks), v_p = -delta / |delta|^2 a
    concave one (|delta|^2 = |delta0|^2 - 2t: the end b sticks).  The count of trial RK4 steps
    (4 policy calls each) is bounded by 12."""
    from uavgames.pursuit import kinematic as km

    def linear(d):
        return -1.0 * d

    def inverse(d):
        return -d / np.sum(d * d, axis=-1, keepdims=True)

    cases = [(linear, 0.5, [[2.0, 0.0]]), (linear, 1.0, [[3.0, 0.0]]), (linear, 1.0, [[1.2, 1.6], [0.0, 2.9]]),
             (inverse, 0.5, [[2.0, 0.0]]), (inverse, 0.25, [[1.0, 1.0], [0.0, 1.7]])]
    for policy, h, d0 in cases:
        calls, trials = [0], []

        def pp(d, policy=policy):
            calls[0] += 1
            return policy(d)

        def counted(f, x0, hh, r, _orig=km._locate_capture):
            c0 = calls[0]
            out = _orig(f, x0, hh, r)
            trials.append((calls[0] - c0) // 4)
            return out

        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(km, "_locate_capture", counted)
            res = simulate_kinematic(np.array(d0), pp, lambda d: 0.0 * d, h, 10.0, capture_radius=0.3)
        assert res.captured.all() and trials
        assert max(trials) <= 12, trials
        for g, start in enumerate(np.array(d0)):  # the crossing of an RK4 written out here, by brentq
            np.testing.assert_allclose(res.t_capture[g], _rk4_crossing(policy, start, h, 0.3), rtol=1e-12)


def test_a_policy_failing_at_a_sample_point_ends_only_that_game():
    calls = []

    def pp(d):
        calls.append(len(d))
        v = np.ones_like(d)
        if len(calls) == 6:  # the sample call at t = 1: NaN for game 0 only
            v[0] = np.nan
        return v

    res = simulate_kinematic((np.zeros((2, 1)), np.array([[3.0], [30.0]])), pp, lambda d: 0.0 * d, 1.0, 3.0,
                             capture_radius=0.1)
    assert res.exit_reason == (GameExit.DIVERGED, GameExit.TIME_LIMIT)
    np.testing.assert_array_equal(res.t_end, [1.0, 3.0])
    assert calls[6:] and all(n == 1 for n in calls[6:])  # game 0 is no longer stepped
    np.testing.assert_allclose(res.xi_p[:, 1, 0], [0.0, 1.0, 2.0, 3.0], atol=1e-12)
    np.testing.assert_allclose(res.xi_p[:, 0, 0], [0.0, 1.0, 1.0, 1.0], atol=1e-12)
    np.testing.assert_array_equal(res.v_p[:, 0, 0], [1.0, 0.0, 0.0, 0.0])
