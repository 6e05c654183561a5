"""delay.roots: the step rules of ``_newton`` (step cap, drift limit, stall stop, rounding-floor stop,
the real-axis projection, the iteration cap), clusters beside a close complex root, and the arguments
of ``rightmost_roots`` (issue 13: mutation testing of the math core).

Oracles: stubs of the characteristic function whose ``tr(Delta^-1 Delta')`` is a chosen constant, so
every Newton step ``s <- s - 1 / tr`` is known exactly and the documented rules (``diverged`` when a step
exceeds ``10 (1 + |s0|)`` or an iterate leaves ``max_drift``; stop when the step is at the rounding floor
``4 eps (1 + |s|)`` or has not decreased four times; return the iterate of the smallest step) are checked
by counting evaluations; ``det Delta = f(s)^n`` for ``A0 = a I_n``, ``A1 = b I_n``, where Newton on
``det`` is the iteration ``s <- s - (f / f') / n`` written here; Lambert W roots; a real 2 x 2 block
``[[x, y], [-y, x]]`` whose roots are ``x +- j y`` exactly.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.special import lambertw

import uavgames.delay.roots as R
from uavgames.delay import rightmost_roots
from uavgames.errors import ConvergenceError

EPS = np.finfo(float).eps


class ConstTr:
    """A stand-in for ``_Char`` with ``tr(Delta^-1 Delta') = t`` everywhere (or from a list)."""

    def __init__(self, t):
        self.t = list(t) if isinstance(t, (list, tuple)) else None
        self.c = t
        self.calls = 0

    def log_det_derivative(self, s):
        self.calls += 1
        if self.t is not None:
            return complex(self.t[min(self.calls - 1, len(self.t) - 1)])
        return complex(self.c)


def test_constant_steps_stall_after_four_and_return_the_first_iterate():
    ch = ConstTr(1e3)  # every step is 1e-3: not smaller than the best after the first
    z, diverged, step = R._newton(ch, 0.0)
    assert ch.calls == 5 and diverged is False
    assert z == -1e-3 and step == 1e-3


def test_a_smaller_step_resets_the_stall_count():
    # steps 1e-3, 2e-3 (stall 1), 0.5e-3 (best, reset), then 1e-3 for ever (4 stalls)
    ch = ConstTr([1e3, 500.0, 2e3, 1e3])
    z, diverged, step = R._newton(ch, 0.0)
    assert ch.calls == 7 and diverged is False
    assert z == pytest.approx(-3.5e-3, abs=1e-18) and step == 0.5e-3


@pytest.mark.parametrize("s0, a, converged", [(3.0, 8 * EPS, True), (3.0, 14 * EPS, True),
                                              (3.0, 18 * EPS, False), (0.0, 3 * EPS, True),
                                              (0.0, 6 * EPS, False)])
def test_rounding_floor_stop_is_four_eps_of_one_plus_modulus(s0, a, converged):
    """A step ``a`` at ``|s| ~ s0``: returned after one evaluation when ``a <= 4 eps (1 + |s|)``,
    else after the four stalls (five evaluations); the iterate is the same, s0 - a."""
    ch = ConstTr(1.0 / a)
    z, diverged, step = R._newton(ch, s0)
    assert diverged is False and step == pytest.approx(a, rel=1e-12)
    assert z == s0 - 1.0 / (1.0 / a)
    assert ch.calls == (1 if converged else 5)


def test_step_cap_is_ten_of_one_plus_start_modulus():
    # at s0 = 0 the cap is 10: a step of exactly 10 is taken, 10.5 is a divergence
    ch = ConstTr(0.1)
    assert 1.0 / complex(0.1) == 10.0
    z, diverged, _ = R._newton(ch, 0.0, maxit=1)
    assert diverged is False and z == -10.0
    z, diverged, step = R._newton(ConstTr(1 / 10.5), 0.0)
    assert diverged is True and z == 0.0 and step == math.inf
    # at s0 = 1 the cap is 20
    z, diverged, _ = R._newton(ConstTr(1 / 19.0), 1.0, maxit=1)
    assert diverged is False and z == pytest.approx(-18.0)
    z, diverged, _ = R._newton(ConstTr(1 / 21.0), 1.0, maxit=1)
    assert diverged is True and z == 1.0


def test_drift_limit_is_strict():
    # steps of -1: s = 1 is at |s - s0| = 1 = max_drift (kept), s = 2 is beyond (diverged, best returned)
    z, diverged, step = R._newton(ConstTr(-1.0), 0.0, maxit=1, max_drift=1.0)
    assert diverged is False and z == 1.0
    z, diverged, step = R._newton(ConstTr(-1.0), 0.0, maxit=3, max_drift=1.0)
    assert diverged is True and z == 1.0 and step == 1.0


def test_iteration_cap_is_one_hundred_steps():
    """det Delta = f(s)^20 (A0 = -I_20, A1 = 0.2 I_20): with m = 1 Newton on det is
    s <- s - (f / f') / 20, linear with ratio 0.95, so from 0.1 off the root it is still converging
    after 100 steps, and returns the 100th iterate (the hand iteration)."""
    n, a, b = 20, -1.0, 0.2
    ch = R._Char(a * np.eye(n), b * np.eye(n), 1.0, False)
    s = s0 = -0.5
    for _ in range(100):
        f = s - a - b * np.exp(-s)
        fp = 1 + b * np.exp(-s)
        s = s - f / fp / n
    z, diverged, step = R._newton(ch, s0)
    assert diverged is False
    assert abs(z - s) < 1e-12
    r = -0.6259832407340479  # the root (brentq in test_roots_newton_oracles)
    assert 1e-5 < abs(z - r) < 1e-2


def test_a_start_off_the_axis_is_not_projected():
    """A start with Im = 1 (not on the axis) next to the root W0(-0.5) = -0.79 + 0.77 j of
    s + 0.5 e^{-s}: a complex Newton iteration, which lands on it."""
    r = complex(lambertw(-0.5, 0))
    ch = R._Char(np.array([[0.0]]), np.array([[-0.5]]), 1.0, False)
    z, diverged, _ = R._newton(ch, complex(-0.75, 1.0))
    assert not diverged and abs(z - r) < 1e-14


# ----------------------------------------------------------------------------- clusters
def test_a_double_complex_root_next_to_a_close_simple_root():
    """A0 = blockdiag(N, [[x, y], [-y, x]]), A1 = blockdiag(-0.5 I_2, 0): the double root
    r = W0(-0.5) (det of the chain f^2) and the simple root x + j y = r + 1e-3.  The circle of the
    double root stays below 0.4 of the distance 1e-3: two copies of r, the simple root apart."""
    r = complex(lambertw(-0.5, 0))
    q = r + 1e-3
    A0 = np.zeros((4, 4))
    A0[0, 1] = 1.0
    A0[2:, 2:] = [[q.real, q.imag], [-q.imag, q.real]]
    A1 = np.zeros((4, 4))
    A1[:2, :2] = -0.5 * np.eye(2)
    ch = R._Char(A0, A1, 1.0, False)
    upper, dropped = R._resolve_clusters(ch, [r + 1e-8, r - 1e-8j, q])
    assert dropped == 0 and len(upper) == 3
    assert abs(upper[0] - r) < 1e-8 and abs(upper[1] - r) < 1e-8
    assert upper[2] == q


# ----------------------------------------------------------------------------- rightmost_roots
A0 = np.array([[-1.0, 0.5], [-0.3, -2.0]])
A1 = np.array([[-0.5, 0.2], [0.1, -1.0]])


def test_rightmost_roots_defaults():
    r = rightmost_roots(A0, A1, 0.5)
    assert len(r) == 6
    for s in r:
        D = s * np.eye(2) - A0 - np.exp(-0.5 * s) * A1
        assert np.linalg.svd(D, compute_uv=False)[-1] < 1e-10 * (1 + abs(s))


def test_rightmost_roots_forwards_max_nodes_and_rtol():
    # default max_nodes 120: a first level above it is cut to 120 and cannot be confirmed
    with pytest.raises(ConvergenceError, match=r"up to 120 Chebyshev"):
        rightmost_roots(A0, A1, 1000.0)
    with pytest.raises(ConvergenceError, match=r"up to 10 Chebyshev"):
        rightmost_roots(A0, A1, 0.5, max_nodes=10)
    # an rtol no two levels can meet
    with pytest.raises(ConvergenceError):
        rightmost_roots(A0, A1, 0.5, rtol=-1.0)
    # method is forwarded: 'general' collocates the (dense) block, the same roots
    np.testing.assert_allclose(rightmost_roots(A0, A1, 0.5, method="general"), rightmost_roots(A0, A1, 0.5),
                               atol=1e-12)
