"""The shared policy-iteration driver: stopping rule, budget, stability checks, records, messages."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uavgames.errors import ConvergenceError, NotStabilizingError
from uavgames.linalg import (
    PolicyIteration,
    gare_residual,
    iteration_budget,
    kleinman,
    policy_iteration,
    solve_lyapunov,
)


def _halving(g0: float = 0.0):
    """P_k = g_k, g_(k+1) = g_k / 2 + 1: exact in binary, P_k = 2 - 2^(1-k) from g_0 = 0."""
    calls = []

    def evaluate(k, g):
        calls.append(k)
        return np.array([[g]]), {"k": k}

    def improve(k, P, info, g):
        assert info == {"k": k}
        return g / 2 + 1

    return evaluate, improve, calls


def test_stops_on_the_relative_P_step_and_records_every_iterate():
    evaluate, improve, calls = _halving()
    tol = 2.0**-20
    run = policy_iteration(evaluate, improve, 0.0, tol=tol, max_iter=100, who="t")
    # ||P_k - P_(k-1)|| = 2^(1-k) <= tol max(1, P_k) = 2^-20 (2 - 2^(1-k)) first at k = 21
    assert isinstance(run, PolicyIteration)
    assert run.iterations == 22 and calls == list(range(22))
    assert [s.k for s in run.steps] == list(range(22))
    assert run.steps[0].P_step == math.inf
    assert [s.P_step for s in run.steps[1:]] == [2.0 ** (1 - k) for k in range(1, 22)]
    assert all(math.isnan(s.gain_step) for s in run.steps)
    assert run.steps[-2].P_step > tol * max(1.0, float(run.steps[-2].P[0, 0]))  # not one iteration early
    assert run.P[0, 0] == 2.0 - 2.0**-20 and run.gains == run.P[0, 0] / 2 + 1
    assert run.steps[5].gains == run.steps[6].P[0, 0]  # improved gains are what the next iterate evaluates


def test_the_first_iterate_stops_only_through_accept():
    const = (lambda k, g: (np.eye(2), None)), (lambda k, P, info, g: g)
    run = policy_iteration(*const, 0, tol=1e-12, max_iter=10, who="t")
    assert run.iterations == 2 and run.steps[1].P_step == 0.0  # no P step at k = 0
    seen = []
    run = policy_iteration(*const, 0, tol=1e-12, max_iter=10, who="t", accept=lambda P: seen.append(P) or True)
    assert run.iterations == 1 and len(seen) == 1
    evaluate, improve, _ = _halving()
    run = policy_iteration(evaluate, improve, 0.0, tol=0.0, max_iter=50, who="t", accept=lambda P: P[0, 0] >= 1.75)
    assert run.iterations == 4 and run.P[0, 0] == 1.75  # P = 0, 1, 1.5, 1.75


def test_gain_of_requires_the_gain_to_settle_too():
    # P settles at once but the gain keeps moving by 1: only the budget ends it
    evaluate = lambda k, g: (np.ones((1, 1)), None)  # noqa: E731
    improve = lambda k, P, info, g: g + np.ones((1, 2))  # noqa: E731
    advice_calls = []

    def advice():
        advice_calls.append(1)
        return "try harder."

    with pytest.raises(ConvergenceError) as exc:
        policy_iteration(evaluate, improve, np.zeros((1, 2)), tol=1e-3, max_iter=5, who="alg-x", gain_of=lambda g: g,
                         step_label="||F_k - F_(k-1)||_F", advice=advice)
    assert str(exc.value) == ("alg-x: not converged after 5 iterations (last ||F_k - F_(k-1)||_F = 1.41); "
                              "try harder.")
    assert advice_calls == [1]
    # the same loop with a gain that settles converges, and records the gain step
    run = policy_iteration(evaluate, lambda k, P, info, g: g / 2, np.ones((1, 2)), tol=0.3, max_iter=20, who="t",
                           gain_of=lambda g: g)
    steps = [s.gain_step for s in run.steps]
    assert steps == pytest.approx([np.sqrt(2) / 2 ** (k + 1) for k in range(len(steps))], rel=1e-15)
    assert steps[-1] <= 0.3 < steps[-2]


def test_budget_messages_and_the_minimum_budget():
    evaluate, improve, _ = _halving()
    with pytest.raises(ConvergenceError, match=r"^t: not converged after 3 iterations \(last step "
                       r"\|\|P_k - P_\(k-1\)\|\|_F = 0\.5, tol = 0\); go on\.$"):
        policy_iteration(evaluate, improve, 0.0, tol=0.0, max_iter=3, who="t", show_tol=True, advice="go on.")
    with pytest.raises(ConvergenceError, match=r"after 1 iterations \(last step .* = nan\)"):
        policy_iteration(evaluate, improve, 0.0, tol=0.0, max_iter=1, who="t")
    for bad in (0, -2):
        with pytest.raises(ConvergenceError, match=f"t: max_iter must be >= 1, got {bad}"):
            policy_iteration(evaluate, improve, 0.0, tol=0.0, max_iter=bad, who="t")
    assert iteration_budget(3.0, "t") == 3


def _scalar_closed_loop(a_of_k):
    """Gains g = k (the index of the iterate they are for); closed loop [[a_of_k(k)]]."""
    return dict(evaluate=lambda k, g: (np.array([[float(k)]]), None), improve=lambda k, P, info, g: g + 1,
                closed_loop=lambda g: np.array([[a_of_k(g)]]))


def test_closed_loop_checks_the_initial_gains_and_every_improved_gain():
    with pytest.raises(NotStabilizingError, match="t: the initial gains do not stabilize"):
        policy_iteration(gains0=0, tol=0.0, max_iter=5, who="t", **_scalar_closed_loop(lambda k: 1.0))
    # the gains of iterate 3 are unstable: the default error names iterate 3 and its spectral abscissa
    with pytest.raises(ConvergenceError, match=r"t: iterate 3 lost closed-loop stability \(spectral abscissa 0\.5\)"):
        policy_iteration(gains0=0, tol=0.0, max_iter=10, who="t", **_scalar_closed_loop(lambda k: 0.5 if k >= 3 else -1))
    seen = []

    def unstable(k, alpha):
        seen.append((k, alpha))
        return ValueError(f"custom {k}")

    with pytest.raises(ValueError, match="custom 3"):
        policy_iteration(gains0=1, start=1, tol=0.0, max_iter=10, who="t", on_unstable=unstable,
                         **_scalar_closed_loop(lambda k: 0.0 if k >= 3 else -1))
    assert seen == [(3, 0.0)]  # alpha = 0 is not Hurwitz
    with pytest.raises(ValueError, match="custom 1"):
        policy_iteration(gains0=1, start=1, tol=0.0, max_iter=10, who="t", on_unstable=unstable,
                         **_scalar_closed_loop(lambda k: 2.0))


def test_check_last_decides_what_an_exhausted_budget_reports():
    # three evaluations (gains 0, 1, 2); the gains improved last (3, never evaluated) are unstable
    cl = _scalar_closed_loop(lambda k: 1.0 if k >= 3 else -1.0)
    with pytest.raises(ConvergenceError, match="iterate 3 lost closed-loop stability"):
        policy_iteration(gains0=0, tol=0.0, max_iter=3, who="t", check_last=True, **cl)
    with pytest.raises(ConvergenceError, match="not converged after 3 iterations"):
        policy_iteration(gains0=0, tol=0.0, max_iter=3, who="t", check_last=False, **cl)
    # a converged run never checks gains it will not evaluate
    cl = _scalar_closed_loop(lambda k: 1.0 if k >= 1 else -1.0)
    run = policy_iteration(gains0=0, tol=0.0, max_iter=3, who="t", accept=lambda P: True, **cl)
    assert run.iterations == 1


def test_kleinman_is_the_driver_with_a_lyapunov_evaluation():
    """The driver reproduces kleinman's iterates when given the Newton-Kleinman steps by hand."""
    rng = np.random.default_rng(3)
    n = 4
    A = rng.standard_normal((n, n)) - 3 * np.eye(n)
    B = rng.standard_normal((n, 2))
    Q, R = np.eye(n), np.eye(2)
    K0 = np.zeros((2, n))
    ref = kleinman(A, B, Q, R, K0)

    def evaluate(k, K):
        Qk = Q + K.T @ R @ K
        return solve_lyapunov(A - B @ K, 0.5 * (Qk + Qk.T)), None

    run = policy_iteration(evaluate, lambda k, P, info, K: np.linalg.solve(R, B.T @ P), K0, tol=1e-12,
                           max_iter=100, who="t", closed_loop=lambda K: A - B @ K,
                           accept=lambda P: gare_residual(A, B, Q, R, P) <= 1e-12)
    assert run.iterations == ref.iterations
    assert all(np.array_equal(s.P, X) for s, X in zip(run.steps, ref.iterates))
    assert ref.history == tuple(s.P_step for s in run.steps[1:])
