"""pursuit.value's two numerical kernels against SciPy: the root of the scalar HJI ``G(p) = c``
(safeguarded Newton vs ``brentq``, and the Newton's step budget from its asymptote start) and
``int_0^P sqrt(G)`` (composite Gauss-Legendre plus the exact tail vs ``quad``); the closed form
of equal weights ``r_p = r_e``; integer input (issue 13: pursuit.value's surviving mutants)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from uavgames.pursuit import ExactValue
from uavgames.pursuit import value as value_module
from uavgames.pursuit.game import log_cosh
from uavgames.pursuit.value import closing_speed, hji_scalar

EPS = np.finfo(float).eps
# (lam_p, lam_e, r_p, r_e): lam_p > lam_e and lam_p / r_p > lam_e / r_e in each; r_e below and above r_p;
# (2, 1, 1, 2) has lam_e * r_e = lam_p / r_p; (2, 1.9, 1, 0.96) is close to lam_p / r_p = lam_e / r_e
GAMES = [(2.0, 1.0, 1.0, 0.6), (1.5, 1.0, 1.0, 1.3), (2.0, 1.0, 1.0, 2.0), (3.0, 1.0, 0.5, 0.3),
         (5.0, 4.0, 0.2, 0.17), (10.0, 1.0, 1.0, 0.11), (2.0, 1.9, 0.3, 3.0), (2.0, 1.9, 1.0, 0.96)]
C = np.logspace(-12, 8, 81)


def _brentq_root(c: float, lp: float, le: float, rp: float, re: float) -> float:
    hi = 1.0
    while hji_scalar(hi, lp, le, rp, re) < c:
        hi *= 2.0
    return brentq(lambda x: float(hji_scalar(x, lp, le, rp, re)) - c, 0.0, hi, xtol=1e-300, rtol=4 * EPS,
                  maxiter=500)


def _newton(c, lp, le, rp, re):
    return value_module._newton_root(np.asarray(c, float), lp, le, np.full(np.shape(c), rp), np.full(np.shape(c), re))


@pytest.mark.parametrize("game", GAMES)
def test_newton_root_agrees_with_brentq_to_the_conditioning_of_G(game):
    lp, le, rp, re = game
    p = _newton(C, *game)
    for c, got in zip(C, p):
        ref = _brentq_root(c, *game)
        term_p = 2.0 * rp * lp * float(log_cosh(ref / (2.0 * rp)))
        # G = term_p - term_e is evaluated to a few eps of term_p: that over the slope G' is p's own resolution
        bound = 64 * EPS * (c + term_p) / float(closing_speed(ref, lp, le, rp, re)) + 8 * EPS * ref
        assert abs(got - ref) <= bound, (c, got, ref, bound)


@pytest.mark.parametrize("game", GAMES)
def test_newton_takes_at_most_seven_steps_from_its_start(monkeypatch, game):
    """From the asymptote with the smaller residual, Newton converges quadratically: 7 steps reach the
    rounding level for every c in [1e-12, 1e8] (a far start, such as the larger of the two asymptotes'
    roots for small c when beta < 0, halves p per step and needs up to 25)."""
    full = _newton(C, *game)
    monkeypatch.setattr(value_module, "_MAX_NEWTON", 7)
    np.testing.assert_array_equal(_newton(C, *game), full)


def test_newton_of_a_vector_of_mixed_weights(monkeypatch):
    """One call, per-element weights r_p, r_e (as ExactValue._abs_p passes them for several axes)."""
    lp, le = 2.0, 1.0
    rp = np.array([1.0, 1.0, 1.0, 0.5, 1.0])
    re = np.array([0.6, 1.3, 2.0, 0.3, 0.55])
    c = np.array([1e-10, 3.0, 1e6, 0.02, 40.0])
    monkeypatch.setattr(value_module, "_MAX_NEWTON", 7)
    got = value_module._newton_root(c, lp, le, rp, re)
    ref = [_brentq_root(ci, lp, le, a, b) for ci, a, b in zip(c, rp, re)]
    np.testing.assert_allclose(got, ref, rtol=1e-13)


def test_a_root_not_converged_in_the_step_budget_is_a_named_error(monkeypatch):
    """The compiled loop counts the elements that used up ``_MAX_NEWTON`` steps (read at call time): one
    such element among converged ones is a ConvergenceError, never a silently returned iterate."""
    from uavgames.errors import ConvergenceError

    lp, le, rp, re = GAMES[0]
    c = np.array([3.0, 40.0, 1e-4])
    full = _newton(c, lp, le, rp, re)
    monkeypatch.setattr(value_module, "_MAX_NEWTON", 1)  # from the asymptote start no root is exact at step 1
    with pytest.raises(ConvergenceError, match="did not converge in 1 safeguarded Newton steps"):
        _newton(c, lp, le, rp, re)
    monkeypatch.setattr(value_module, "_MAX_NEWTON", 7)
    np.testing.assert_array_equal(_newton(c, lp, le, rp, re), full)


def _quad_sqrt_g(P: float, lp, le, rp, re, h: float) -> float:
    """int_0^P sqrt(G) by quad, in pieces of the panel width (each piece smooth and short)."""
    f = lambda x: np.sqrt(max(float(hji_scalar(x, lp, le, rp, re)), 0.0))  # noqa: E731
    edges = np.unique(np.r_[np.arange(0.0, P, h), P])
    return sum(quad(f, a, b, epsabs=0.0, epsrel=1e-13, limit=200)[0] for a, b in zip(edges[:-1], edges[1:]))


@pytest.mark.parametrize("game", GAMES)
def test_sqrt_g_integral_against_quad_inside_the_panels_and_beyond_the_tail(game):
    lp, le, rp, re = game
    ev = ExactValue.of(lp, le, [1.3], [rp], [re])
    h, n_pan = ev._panel_h[0], ev._panel_cum[0].size - 1
    tail = h * n_pan
    P = np.array([0.05, 0.7, 0.5 * h, 3.3 * h, 0.5 * tail, tail - 0.3 * h, tail, 1.5 * tail, 4.0 * tail])
    got = ev._sqrt_g_integral(P, 0)
    ref = np.array([_quad_sqrt_g(x, lp, le, rp, re, h) for x in P])
    # measured: at most 8e-15 relative (the pieces' quad is asked for 1e-13)
    np.testing.assert_allclose(got, ref, rtol=2e-13)
    # and the value that uses it: V(P) = sqrt(G(P)/q) P - int_0^P sqrt(G) / sqrt(q) at the point whose gradient is P
    q = 1.3
    for x, integral in zip(P[[1, 4, 7]], ref[[1, 4, 7]]):
        want = np.sqrt(hji_scalar(x, lp, le, rp, re) / q) * x - integral / np.sqrt(q)
        assert float(ev.axis_values_of_p(np.array([x]))[0]) == pytest.approx(want, rel=1e-12)


def test_equal_weights_use_the_closed_form_and_mix_with_newton_axes():
    """r_p = r_e = r: G(p) = 2 r (lam_p - lam_e) log cosh(p / 2 r), so |p| = 2 r acosh(exp(c / (2 r (lam_p - lam_e))));
    lam_p - lam_e = 2 here (a value of 1 hides a product written as a quotient)."""
    lp, le, q = 3.0, 1.0, np.array([0.7, 1.3])
    ev = ExactValue.of(lp, le, q, [0.4, 1.0], [0.4, 0.6])  # axis 0 equal weights, axis 1 not
    delta = np.array([[1.5, 0.0], [-0.2, 2.0], [0.0, -3.0], [40.0, 1e-3]])
    grad = ev.gradient(delta)
    c = q * delta ** 2
    closed = 2 * 0.4 * np.arccosh(np.exp(c[:, 0] / (2 * 0.4 * (lp - le))))
    np.testing.assert_allclose(np.abs(grad[:, 0]), closed, rtol=1e-13)
    np.testing.assert_array_equal(np.sign(grad), np.sign(delta))
    assert grad[0, 1] == 0.0 and grad[2, 0] == 0.0  # a zero component has a zero gradient on either kind of axis
    for i in (1, 2, 3):
        assert abs(grad[i, 1]) == pytest.approx(_brentq_root(c[i, 1], lp, le, 1.0, 0.6), rel=1e-13)


def test_integer_input_is_taken_as_numbers():
    ev = ExactValue.of(2.0, 1.0, [1.0, 2.0], [1.0, 1.0], [0.6, 2.0])
    np.testing.assert_array_equal(ev.axis_values_of_p([[1, 2], [-3, 0]]),
                                  ev.axis_values_of_p([[1.0, 2.0], [-3.0, 0.0]]))
    np.testing.assert_array_equal(ev.delta_of_p([[1, 2]]), ev.delta_of_p([[1.0, 2.0]]))
    np.testing.assert_array_equal(ev.value([[1, -2]]), ev.value([[1.0, -2.0]]))
