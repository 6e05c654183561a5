"""Mutation gaps of uavgames.linalg.iteration (issue 13): the stopping rule at its boundaries (tol = 0, a gain
norm > 1), the records, the defaults (check_last, advice, kleinman's budget and rtol), L0, and kleinman's
messages word for word (scalar problems solved by hand)."""

from __future__ import annotations

import numpy as np
import pytest

import uavgames.linalg.iteration as iteration
from uavgames.errors import ConvergenceError, NotStabilizingError, RiccatiError, ShapeError
from uavgames.linalg import kleinman, policy_iteration


def _halving():
    """P_k = g_k, g_(k+1) = g_k / 2 + 1 from g_0 = 0: P = 0, 1, 1.5, 1.75, ... (exact in binary)."""
    return (lambda k, g: (np.array([[g]]), {"k": k})), (lambda k, P, info, g: g / 2 + 1)


def _scalar_closed_loop(a_of_k):
    """Gains g = k (the index of the iterate they are for); closed loop [[a_of_k(k)]]."""
    return dict(evaluate=lambda k, g: (np.array([[float(k)]]), None), improve=lambda k, P, info, g: g + 1,
                closed_loop=lambda g: np.array([[a_of_k(g)]]))


# ----------------------------------------------------------------------------- policy_iteration
def test_check_last_is_on_by_default():
    # three evaluations (gains 0, 1, 2); the gains improved last (3) are unstable and are reported
    cl = _scalar_closed_loop(lambda k: 1.0 if k >= 3 else -1.0)
    with pytest.raises(ConvergenceError, match=r"^t: iterate 3 lost closed-loop stability \(spectral abscissa 1\)\.$"):
        policy_iteration(gains0=0, tol=0.0, max_iter=3, who="t", **cl)


def test_without_check_last_every_gain_but_the_last_is_still_checked():
    # max_iter = 3: the gains for iterate 2 (improved at i = 1 < budget - 1) are checked
    cl = _scalar_closed_loop(lambda k: 1.0 if k >= 2 else -1.0)
    with pytest.raises(ConvergenceError, match=r"^t: iterate 2 lost closed-loop stability"):
        policy_iteration(gains0=0, tol=0.0, max_iter=3, who="t", check_last=False, **cl)


def test_default_advice_and_the_P_step_of_a_two_iterate_run():
    evaluate, improve = _halving()
    with pytest.raises(ConvergenceError) as exc:
        policy_iteration(evaluate, improve, 0.0, tol=0.0, max_iter=2, who="t")
    # P = 0, 1: the last step is 1
    assert str(exc.value) == ("t: not converged after 2 iterations (last step ||P_k - P_(k-1)||_F = 1); "
                              "increase max_iter or start from better initial gains.")


def test_a_step_label_names_the_P_step_too():
    evaluate, improve = _halving()
    with pytest.raises(ConvergenceError) as exc:
        policy_iteration(evaluate, improve, 0.0, tol=0.0, max_iter=3, who="t", step_label="||X||", advice="a.")
    assert str(exc.value) == "t: not converged after 3 iterations (last ||X|| = 0.5); a."


def test_gain_step_message_reports_the_last_step_with_the_default_label():
    # P constant (settles at once), the gain halves from 1: steps 0.5, 0.25, 0.125, 0.0625
    evaluate = lambda k, g: (np.ones((1, 1)), None)  # noqa: E731
    with pytest.raises(ConvergenceError) as exc:
        policy_iteration(evaluate, lambda k, P, info, g: g / 2, np.ones((1, 1)), tol=0.0, max_iter=4, who="t",
                         gain_of=lambda g: g, advice="go.")
    assert str(exc.value) == "t: not converged after 4 iterations (last gain step = 0.0625); go."


def test_a_step_of_exactly_zero_settles_at_tol_zero():
    const_P = lambda k, g: (np.eye(2), None)  # noqa: E731
    run = policy_iteration(const_P, lambda k, P, info, g: g, 0, tol=0.0, max_iter=5, who="t")
    assert run.iterations == 2 and run.steps[1].P_step == 0.0
    run = policy_iteration(const_P, lambda k, P, info, g: g, np.ones((2, 2)), tol=0.0, max_iter=5, who="t",
                           gain_of=lambda g: g)
    assert run.iterations == 2 and run.steps[1].gain_step == 0.0


def test_the_gain_tolerance_scales_with_the_gain_norm():
    # g_k = 10 + 2^-k (g_0 = 11), P constant: gain steps 2^-(k+1) against tol max(1, |g_(k+1)|) = 0.01 (10 + ...):
    # k = 3 is the first with 2^-4 = 0.0625 <= 0.100625
    evaluate = lambda k, g: (np.ones((1, 1)), None)  # noqa: E731
    run = policy_iteration(evaluate, lambda k, P, info, g: 10 + (g - 10) / 2, np.array([[11.0]]), tol=0.01,
                           max_iter=20, who="t", gain_of=lambda g: g)
    assert run.iterations == 4
    assert [s.gain_step for s in run.steps] == [0.5, 0.25, 0.125, 0.0625]


def test_each_step_records_what_evaluate_returned():
    evaluate, improve = _halving()
    run = policy_iteration(evaluate, improve, 0.0, tol=2.0**-4, max_iter=50, who="t")
    assert [s.info for s in run.steps] == [{"k": k} for k in range(run.iterations)]


# ------------------------------------------------------------------------------------ kleinman
# scalar CARE a = b = q = r = 1 (p* = 1 + sqrt 2) from K0 = 2: A_0 = -1, -2 p_0 + 1 + 4 = 0 -> p_0 = 2.5;
# K_1 = 2.5, A_1 = -1.5, -3 p_1 + 1 + 6.25 = 0 -> p_1 = 29/12; relative residual of p_0:
# |2 p - p^2 + 1| / (2 p + p^2 + 1) = 0.25 / 12.25.
CARE = (1.0, 1.0, 1.0, 1.0)


def test_kleinman_not_converged_message():
    with pytest.raises(ConvergenceError) as exc:
        kleinman(*CARE, [[2.0]], max_iter=2)
    assert str(exc.value) == ("kleinman: not converged after 2 iterations (last step ||P_k - P_(k-1)||_F = 0.0833, "
                              "tol = 1e-12); increase max_iter, loosen tol or start closer to the solution.")


def test_kleinman_budget_message_names_kleinman():
    with pytest.raises(ConvergenceError, match=r"^kleinman: max_iter must be >= 1, got 0"):
        kleinman(*CARE, [[2.0]], max_iter=0)


def test_kleinman_default_budget_is_100_solves():
    # a negative tol never stops: only the budget does
    with pytest.raises(ConvergenceError, match=r"^kleinman: not converged after 100 iterations"):
        kleinman(*CARE, [[2.0]], tol=-1.0)


def test_kleinman_final_check_uses_rtol_1e_9_by_default():
    # tol = 0.1: the residual 0.25 / 12.25 = 0.0204 of p_0 is accepted by the loop, not by the final check
    with pytest.raises(RiccatiError, match=r"relative residual 0\.0204 > rtol = 1e-09"):
        kleinman(*CARE, [[2.0]], tol=0.1)
    res = kleinman(*CARE, [[2.0]], tol=0.1, rtol=0.05)
    assert res.iterations == 1 and res.P[0, 0] == 2.5
    assert res.solution.residual == pytest.approx(0.25 / 12.25, rel=1e-12)


def test_kleinman_accepts_a_residual_equal_to_tol():
    # a = 0, b = q = r = 1: p* = 1, K* = 1; from K0 = K*: -2 p + 1 + 1 = 0 -> p_0 = 1 exactly, residual 0 <= tol = 0
    res = kleinman(0.0, 1.0, 1.0, 1.0, [[1.0]], tol=0.0)
    assert res.iterations == 1 and res.P[0, 0] == 1.0


def test_kleinman_initial_gain_message_for_the_care():
    with pytest.raises(NotStabilizingError) as exc:
        kleinman(*CARE, [[0.0]])
    assert str(exc.value) == ("kleinman: the initial gain does not stabilize the plant: A - B K0 has an eigenvalue "
                              "with real part 1 >= 0; pass a stabilizing K0 (e.g. from pole placement or from "
                              "solve_gare with other weights).")


def test_kleinman_lost_stability_message_for_the_care(monkeypatch):
    # cannot happen in exact arithmetic: force it with an evaluation that returns p_0 = -5 (K_1 = -5, A_1 = 6)
    monkeypatch.setattr(iteration, "solve_lyapunov", lambda A, Q: np.array([[-5.0]]))
    with pytest.raises(ConvergenceError) as exc:
        kleinman(*CARE, [[2.0]])
    assert str(exc.value) == ("kleinman: iterate 1 lost closed-loop stability (spectral abscissa 6). This should "
                              "not happen for the CARE; the problem is probably badly scaled.")


# scalar game a = b = d = q = r = 1, gamma = 0.5 (< gamma* = 1) from K0 = 3, L0 = 0: A_0 = -2,
# -4 p_0 + 1 + 9 = 0 -> p_0 = 2.5; K_1 = 2.5, L_1 = gamma^-2 p_0 = 10, A_1 = 1 - 2.5 + 10 = 8.5.
LOST = ("kleinman: iterate 1 lost closed-loop stability (spectral abscissa 8.5). gamma = 0.5 may be too close to "
        "or below gamma*: increase gamma or start from a better K0 (e.g. the CARE gain).")


@pytest.mark.parametrize("max_iter", [1, 100])
def test_kleinman_game_lost_stability_message_and_check_last(max_iter):
    # with max_iter = 1 the unstable gains are the last improved ones: kleinman checks them (check_last)
    with pytest.raises(ConvergenceError) as exc:
        kleinman(1.0, 1.0, 1.0, 1.0, [[3.0]], 1.0, 0.5, max_iter=max_iter)
    assert str(exc.value) == LOST


def test_kleinman_starts_from_L0():
    # gamma = 2, K0 = 3, L0 = 0.5: A_0 = 1 - 3 + 0.5 = -1.5, Q_0 = 1 + 9 - 4 * 0.25 = 9 -> p_0 = 3;
    # the limit solves 2 p - p^2 + p^2 / 4 + 1 = 0: p = (2 + sqrt 7) / 1.5
    res = kleinman(1.0, 1.0, 1.0, 1.0, [[3.0]], 1.0, 2.0, L0=[[0.5]])
    assert res.iterates[0][0, 0] == pytest.approx(3.0, rel=1e-14)
    assert res.P[0, 0] == pytest.approx((2 + np.sqrt(7)) / 1.5, rel=1e-12)
    assert res.L[0, 0] == pytest.approx(res.P[0, 0] / 4, rel=1e-12)
    # a destabilizing L0 is rejected as the initial gains: A - B K0 + D L0 = 1 - 3 + 2.5 = 0.5
    with pytest.raises(NotStabilizingError, match=r"A - B K0 \+ D L0 has an eigenvalue with real part 0\.5 >= 0"):
        kleinman(1.0, 1.0, 1.0, 1.0, [[3.0]], 1.0, 2.0, L0=[[2.5]])


def test_kleinman_checks_the_shape_of_L0():
    with pytest.raises(ShapeError, match=r"^L0 must have shape 1x1 but has shape 2x1"):
        kleinman(1.0, 1.0, 1.0, 1.0, [[3.0]], 1.0, 2.0, L0=[[0.0], [0.0]])
    with pytest.raises(ShapeError, match=r"^L0 must have shape 2x3 but has shape 1x3"):
        kleinman(-np.eye(3), np.ones((3, 1)), np.eye(3), 1.0, np.zeros((1, 3)), np.ones((3, 2)), 10.0,
                 L0=np.zeros((1, 3)))
