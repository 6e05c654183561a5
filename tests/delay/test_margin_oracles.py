"""delay.margin against independent oracles (issue 13, mutation review of margin/frequency).

Oracles: the scalar closed form ``tau* = arccos(-a/b) / sqrt(b^2 - a^2)`` (``b < -|a|``); the rightmost
root of the complex scalar equation ``s = lam + mu e^{-s tau}`` (one eigenvalue pair of a real 2 x 2
commuting system) from every branch of Lambert W (scipy.special.lambertw), with its crossings
``|j w - lam| = |mu|``, ``tau = (-arg((j w - lam) / mu) mod 2 pi) / w``; hand-made sweeps whose
eigenvalues are given functions of ``w``; and the rules the docstrings state (the frequency range
``[omega_min, omega_max]``, the resolution cut of a pair's crossings).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.special import lambertw

from delay_oracles import WS
from delay_oracles import FakeSweep as _FakeSweep
from uavgames.delay import delay_margin
from uavgames.delay.margin import _polish_crossing, _scan_margin, _unit_crossings


# ----------------------------------------------------------------------------- oracles
def _scalar_margin(a, b):
    """x' = a x + b x(t - tau), b < -|a|: first crossing (tau, w)."""
    w = math.sqrt(b * b - a * a)
    return math.acos(-a / b) / w, w


def _alpha_pair(lam, mu, tau):
    """Rightmost real part of the roots of s = lam + mu e^{-s tau}: s = lam + W_k(mu tau e^{-lam tau}) / tau."""
    z = mu * tau * np.exp(-lam * tau)
    return max((lam + lambertw(z, k) / tau).real for k in range(-40, 41))


def _pair_crossings(lam, mu, kmax=3):
    """(tau, w) of the first kmax branches at both crossing frequencies w = Im lam +- sqrt(|mu|^2 - Re lam^2)."""
    r = math.sqrt(abs(mu) ** 2 - lam.real ** 2)
    out = []
    for w in (lam.imag + r, lam.imag - r):
        if w > 0:
            th = (-np.angle((1j * w - lam) / mu)) % (2 * math.pi)
            out += [((th + 2 * math.pi * k) / w, w) for k in range(kmax)]
    return sorted(out)




# ----------------------------------------------------------------------------- the scan fallback
def test_scan_finds_the_first_of_several_instability_windows():
    """A0 = [[-1, 8], [-8, -1]], A1 = [[0, 1.2], [-1.2, 0]]: the pair lam = -1 + 8j, mu = 1.2j.  Its
    crossings alternate (8.66 rad/s destabilises, 7.34 rad/s restabilises): unstable on (0.114, 0.294),
    (0.839, 1.150), (1.564, 2.007), ...  Scanning [0, 8] (step 0.2, first point inside the first window,
    the second after it, the grid above 1 stable until 1.564) must return the first crossing, 0.114 s."""
    lam, mu = -1 + 8j, 1.2j
    cr = _pair_crossings(lam, mu)
    (t1, w1), (t2, _), (t3, _), (t4, _), (t5, _) = cr[:5]
    for t, sign in [(t1, 1), (t2, -1), (t3, 1), (t4, -1), (t5, 1)]:  # the windows, from Lambert W
        assert sign * _alpha_pair(lam, mu, t * (1 - 1e-6)) < 0 < sign * _alpha_pair(lam, mu, t * (1 + 1e-6))
    assert t1 < 0.2 < t2 < 0.4 and t3 < 1.0 < t4 < 1.175 and 1.525 < t5
    A0 = np.array([[-1.0, 8.0], [-8.0, -1.0]])
    A1 = np.array([[0.0, 1.2], [-1.2, 0.0]])
    tau, w, how = _scan_margin(A0, A1, False, 8.0, math.nan, "frequency-sweep")
    assert how == "scan"
    assert tau == pytest.approx(t1, rel=1e-9) and w == pytest.approx(w1, rel=1e-6)


# ----------------------------------------------------------------------------- closed-form factors
@pytest.mark.parametrize("b", [(-4.0, -2.0), (-2.0, -4.0)])
def test_every_decoupled_pair_factor_is_searched(b):
    """x' = -x + diag(b) x(t - tau) (two 1 x 1 pair factors, in either order): both closed-form crossings
    are listed and the margin is the smaller."""
    exp = sorted(_scalar_margin(-1.0, bb) for bb in b)
    m = delay_margin(-np.eye(2), np.diag(b))
    assert m.paths == ("closed-form", "closed-form")
    assert len(m.crossings) == 2
    assert m.tau == pytest.approx(exp[0][0], rel=1e-12) and m.omega == pytest.approx(exp[0][1], rel=1e-12)
    assert m.crossings[1] == pytest.approx(exp[1], rel=1e-12)


@pytest.mark.parametrize("lo, hi", [(None, 4.0), (4.0, None), (4.0, 4.0 * (1 + 1e-15))])
def test_a_closed_form_crossing_on_an_end_of_the_given_range_counts(lo, hi):
    """x' = -3 x - 5 x(t - tau): crossing at w = sqrt(25 - 9) = 4 exactly, tau = arccos(-0.6) / 4; the range
    [omega_min, omega_max] is closed, so a range that ends at 4 contains it."""
    tau, w = _scalar_margin(-3.0, -5.0)
    assert w == 4.0
    m = delay_margin([[-3.0]], [[-5.0]], omega_min=lo, omega_max=hi, verify=False)
    assert m.tau == pytest.approx(tau, rel=1e-12) and m.omega == 4.0


def test_the_resolution_cut_of_a_pair_scales_with_its_size():
    """x' = -5 x + b x(t - tau), b = -sqrt(25 + w^2), w = 2e-6: the crossing is below 1e-6 * 1.05 (|lam| + |mu|)
    = 1.05e-5, so it is not resolved (the documented cut) and the range in the message starts there."""
    a, w = -5.0, 2e-6
    b = -math.sqrt(a * a + w * w)
    w = math.sqrt(b * b - a * a)
    assert 1e-7 < w < 1e-5
    m = delay_margin([[a]], [[b]], verify=False)
    assert m.delay_independent and math.isinf(m.tau)
    assert "[1.05e-05, 10.5]" in m.message


@pytest.mark.parametrize("lo, hi, found", [(None, 5.0, False), (12.0, 30.0, False), (5.0, 30.0, True)])
def test_a_swept_factor_is_searched_on_the_given_range(lo, hi, found):
    """x' = -x - 50 int_{-tau}^0 x (one swept factor): crossing at w = sqrt(2 b - a^2) = sqrt(99), tau in
    closed form; a range that excludes it finds nothing (det(A0 + tau A1) = -1 - 50 tau has no root tau > 0)."""
    a, b = 1.0, 50.0
    w = math.sqrt(2 * b - a * a)
    tau = (2 * math.pi - math.acos((a * a - b) / b)) / w
    m = delay_margin([[-a]], [[-b]], distributed=True, omega_min=lo, omega_max=hi, verify=False)
    assert m.paths == ("sweep",)
    if found:
        assert m.tau == pytest.approx(tau, rel=1e-10) and m.omega == pytest.approx(w, rel=1e-10)
    else:
        assert m.delay_independent and math.isinf(m.tau) and m.crossings == ()


# ----------------------------------------------------------------------------- hand-made sweeps
def test_a_tangency_records_the_eigenvalue_on_the_circle_not_the_smallest():
    """|mu_1(w)| = 1 / (1 + 0.5 ln(w / 2)^2) touches the circle at w = 2; mu_2 = 0.2 e^{1.3j} stays well inside
    (and is the smallest): the recorded eigenvalue is mu_1(2) = e^{0.7j}."""
    sw = _FakeSweep(lambda w: [0.2 * np.exp(1.3j), np.exp(0.7j) / (1 + 0.5 * math.log(w / 2) ** 2)], 2)
    found, marginal = _unit_crossings(sw, WS, True)
    assert marginal == [] and len(found) == 1
    w, mu = found[0]
    assert w == pytest.approx(2.0, rel=1e-4)
    assert mu == pytest.approx(np.exp(0.7j), abs=1e-8)


# ----------------------------------------------------------------------------- the polish
def test_polish_leaves_a_real_root_crossing_alone():
    """w0 = 0 (a real root through s = 0, exact from det(A0 + tau A1) = 0) is not polished: the input comes
    back even next to the crossing tau = 1/2 of x' = -x + 2 int x (where a root near s = 0 exists)."""
    t0 = 0.5 * (1 + 1e-4)
    assert _polish_crossing(np.array([[-1.0]]), np.array([[2.0]]), True, t0, 0.0) == (t0, 0.0)


# ----------------------------------------------------------------------------- real roots through s = 0, messages
def test_a_real_root_crossing_above_one_second():
    """x' = -x + 0.5 int_{-tau}^0 x: det(A0 + tau A1) = -1 + 0.5 tau = 0 at tau = 2 (s = 0 a root there), and no
    oscillatory crossing: z = e^{-j w tau} = 1 + (w^2 + j w lam) / c = 1 + 2 (w^2 - j w) has |z| > 1 for w > 0."""
    ws = np.geomspace(1e-4, 1e3, 1001)
    assert np.all(np.abs(1 + 2 * (ws ** 2 - 1j * ws)) > 1)
    m = delay_margin([[-1.0]], [[0.5]], distributed=True)
    assert m.tau == pytest.approx(2.0, rel=1e-12) and m.omega == 0.0
    assert m.crossings == ((m.tau, 0.0),) and m.verified_below and m.verified_above


def test_complex_roots_of_det_a0_plus_tau_a1_are_not_crossings():
    """x' = A0 x + c int_{-tau}^0 x, A0 = [[-1, 1], [-1, -1]] (lam = -1 +- j), c = 0.1: det(A0 + tau c I) =
    (c tau - 1)^2 + 1 has only the complex roots tau = 10 +- 10j, so no real root passes s = 0.  The margin
    is the oscillatory crossing: for lam = -1 + j, z = 1 + (w^2 + j w lam) / c on the unit circle is the
    quartic (w^2 - w + c)^2 + w^2 - c^2 = 0 (lam = -1 - j gives none), tau = (-arg z mod 2 pi) / w."""
    c, lam = 0.1, -1 + 1j
    ws = [x.real for x in np.roots([1.0, -2.0, 2 + 2 * c, -2 * c, 0.0]) if abs(x.imag) < 1e-12 and x.real > 1e-9]
    exp = min(((-np.angle(1 + (w * w + 1j * w * lam) / c)) % (2 * math.pi) / w, w) for w in ws)
    m = delay_margin(np.array([[-1.0, 1.0], [-1.0, -1.0]]), c * np.eye(2), distributed=True)
    assert all(w > 0 for _, w in m.crossings)
    assert m.tau == pytest.approx(exp[0], rel=1e-9) and m.omega == pytest.approx(exp[1], rel=1e-9)
    assert m.verified_below and m.verified_above


def test_message_of_a_first_crossing_has_nothing_appended():
    tau, w = _scalar_margin(-1.0, -2.0)
    m = delay_margin([[-1.0]], [[-2.0]])
    assert m.message == f"first crossing at tau = {tau:.6g} s, w = {w:.6g} rad/s"


def test_message_of_a_closed_form_system_names_the_given_range():
    """x' = -2 x + x(t - tau) (|b| < |a|: no crossing), searched on [0.5, 3]."""
    m = delay_margin([[-2.0]], [[1.0]], omega_min=0.5, omega_max=3.0)
    assert m.delay_independent
    assert m.message == "no imaginary-axis crossing for w in [0.5, 3] rad/s: stable for every tau >= 0"


@pytest.mark.parametrize("method", ["general", "auto"])
def test_unresolved_brackets_of_the_boundary_case_are_named(method):
    """x' = J x + J x(t - tau), J defective with the real eigenvalue -1 (beta = 1, a boundary case that holds
    for every delay): |mu(w)| -> 1 as w -> 0 within rounding, brackets there are not counted but named."""
    V = np.array([[1.0, 0.3], [0.2, 1.0]])
    J = V @ np.array([[-1.0, 1.0], [0.0, -1.0]]) @ np.linalg.inv(V)
    m = delay_margin(J, J, method=method)
    assert m.delay_independent and math.isinf(m.tau)
    assert "unresolved near-unit-modulus bracket(s) at w <= " in m.message
    assert "(|mu| within 1e-06 of 1, rounding level: a boundary case) were not counted" in m.message


# ----------------------------------------------------------------------------- which brackets are refined
def _crossing(wc, k, phase):
    """|mu(w)| = k / (k - 1 + w / wc) crosses 1 at w = wc (from outside to inside), with arg mu = phase."""
    return lambda w: k / (k - 1 + w / wc) * np.exp(1j * phase)


@pytest.mark.parametrize("batched", [True, False])
def test_the_brackets_that_can_give_the_smallest_delay_are_refined_to_1e_8(batched):
    """Four crossings of |mu| = 1 at w = 1, 3, 2, 5 with arg mu = 0.5, 1.515, 2 pi - 0.005 and 4.0: delays
    0.5, 0.505 (within 2 % of the smallest), (2 pi - 0.005) / 2 (an argument next to 2 pi, which may wrap to a
    delay near 0, so it is refined as well) and 0.8 (more than 2 % above: an estimate).  The refined ones
    are found to 1e-8 (the bisection's rtol), the estimate to the 1e-4 of the coarse brackets."""
    f = [_crossing(1.0, 2.0, 0.5), _crossing(3.0, 2.0, 1.515), _crossing(2.0, 3.0, 2 * math.pi - 0.005),
         _crossing(5.0, 2.0, 4.0)]
    sw = _FakeSweep(lambda w: [g(w)[()] for g in f], 4)
    found, marginal = _unit_crossings(sw, WS, batched)
    assert marginal == [] and len(found) == 4
    got = {round(float(np.angle(mu)) % (2 * math.pi), 2): w for w, mu in found}
    assert set(got) == {0.5, 1.51, round(2 * math.pi - 0.005, 2), 4.0}
    assert got[0.5] == pytest.approx(1.0, rel=1e-8)
    assert got[1.51] == pytest.approx(3.0, rel=1e-8)
    assert got[round(2 * math.pi - 0.005, 2)] == pytest.approx(2.0, rel=1e-8)
    assert got[4.0] == pytest.approx(5.0, rel=1e-4)


@pytest.mark.parametrize("phase", [0.005, 0.3])
def test_a_crossing_whose_argument_is_near_zero_is_refined(phase):
    """arg mu = 0.005 at w = 2 (delay 0.0025, the smallest; its argument is within 1e-2 of 0, so it is not
    trusted as an estimate) or 0.3 (delay 0.15, the smallest) next to the crossing at w = 1 with delay 0.5:
    both are refined to 1e-8 when the small one is."""
    f = [_crossing(1.0, 2.0, 0.5), _crossing(2.0, 3.0, phase)]
    sw = _FakeSweep(lambda w: [g(w)[()] for g in f], 2)
    found, _ = _unit_crossings(sw, WS, True)
    ws = sorted(w for w, _ in found)
    assert len(ws) == 2
    assert ws[1] == pytest.approx(2.0, rel=1e-8)


# ----------------------------------------------------------------------------- s = 0 a root for every delay
def _tol_every(A0, A1, tau, distributed):
    """The documented axis tolerance 1e-9 max(1, ||A0|| + w ||A1||), w = 1 retarded, tau distributed."""
    w = tau if distributed else 1.0
    return 1e-9 * max(1.0, np.linalg.norm(A0, 2) + w * np.linalg.norm(A1, 2))


@pytest.mark.parametrize("d, every", [(1.5e-9, True), (2.5e-9, False)])
def test_a_retarded_sum_singular_within_the_tolerance_of_both_matrices(d, every):
    """A0 = -1, A1 = 1 - d: sigma_min(A0 + A1) = d against tol = 1e-9 (||A0|| + ||A1||) ~ 2e-9 (not 1e-9 ||A0||):
    d = 1.5e-9 is singular for every delay (margin 0); 2.5e-9 is not, and |b| < |a| has no crossing."""
    A0, A1 = np.array([[-1.0]]), np.array([[1.0 - d]])
    assert bool(abs(float(A0[0, 0] + A1[0, 0])) <= _tol_every(A0, A1, 0.0, False)) is every
    m = delay_margin(A0, A1)
    assert m.zero_root_for_every_tau is every
    if every:
        assert m.tau == 0.0 and m.method == "marginal-at-zero"
    else:
        assert m.delay_independent and math.isinf(m.tau)


def test_a_sum_exactly_at_the_tolerance_is_singular():
    """A0 + A1 = -1e-9 = -tol: sigma_min <= tol counts as singular (s = 0 a root for every delay)."""
    m = delay_margin([[-1e-9]], [[0.0]])
    assert m.zero_root_for_every_tau is True and m.method == "marginal-at-zero"


def test_a_small_distributed_pencil_is_not_singular_for_every_delay():
    """A0 = 1e-10, A1 = -1e-10 (distributed): det(A0 + tau A1) = 1e-10 (1 - tau) is within the tolerance
    1e-9 only for |1 - tau| <= 10 (e.g. at tau = 0 and 1, not at tau = 100): not a root for every delay."""
    A0, A1 = np.array([[1e-10]]), np.array([[-1e-10]])
    for tau, small in [(0.0, True), (1.0, True), (100.0, False)]:
        assert bool(abs(float(A0[0, 0] + tau * A1[0, 0])) <= _tol_every(A0, A1, tau, True)) is small
    m = delay_margin(A0, A1, distributed=True)
    assert m.tau == 0.0 and m.zero_root_for_every_tau is False


def test_a_distributed_system_without_a_delayed_term():
    """x' = -x + 0 int x: no crossing, nothing singular (det(A0 + tau 0) = -1)."""
    m = delay_margin([[-1.0]], [[0.0]], distributed=True)
    assert m.delay_independent and math.isinf(m.tau) and m.zero_root_for_every_tau is False


def test_a_smallest_delay_with_an_argument_above_pi_is_refined():
    """Crossings at w = 1 (arg 0.5: delay 0.5) and w = 10 (arg 4.0 > pi: delay 0.4, the smallest): the one at
    w = 10 is found to 1e-8, its delay taken from the argument in [0, 2 pi)."""
    f = [_crossing(1.0, 2.0, 0.5), _crossing(10.0, 2.0, 4.0)]
    sw = _FakeSweep(lambda w: [g(w)[()] for g in f], 2)
    found, _ = _unit_crossings(sw, WS, True)
    ws = sorted(w for w, _ in found)
    assert len(ws) == 2 and ws[1] == pytest.approx(10.0, rel=1e-8)


def test_the_estimate_uses_only_the_eigenvalue_that_crosses():
    """mu_1 = 3 e^{0.1j} stays outside the circle at every w; mu_2 crosses at w = 2 (arg 3: delay 1.5) and
    mu_3 at w = 1 (arg 0.5: delay 0.5, the smallest).  mu_1's argument is no crossing's: the w = 1 crossing is
    the one refined to 1e-8, and each crossing is recorded with its own eigenvalue."""
    f = [lambda w: 3.0 * np.exp(0.1j), _crossing(2.0, 2.0, 3.0), _crossing(1.0, 2.0, 0.5)]
    sw = _FakeSweep(lambda w: [complex(g(w)) for g in f], 3)
    found, _ = _unit_crossings(sw, WS, True)
    got = sorted((w, round(float(np.angle(mu)), 6)) for w, mu in found)
    assert [a for _, a in got] == [0.5, 3.0]
    assert got[0][0] == pytest.approx(1.0, rel=1e-8) and got[1][0] == pytest.approx(2.0, rel=1e-4)


@pytest.mark.parametrize("crossings", [
    [(2.0, 3.0, 0.005)],                                  # one crossing, argument next to 0
    [(2.0, 3.0, 2 * math.pi - 0.005)],                    # one crossing, argument next to 2 pi
    [(2.0, 3.0, 2 * math.pi - 0.005), (3.0, 2.0, 0.005)],  # two, both next to 0 mod 2 pi
    [(0.5, 2.0, 3.0)],                                    # one crossing with a delay (6 s) far above 1 / w
    [(0.5, 2.0, 3.0), (4.0, 2.0, 2.0)],                   # delays 6 s and 0.5 s
])
def test_every_bracket_that_can_give_the_smallest_delay_is_refined(crossings):
    """A crossing whose argument is within 1e-2 of 0 mod 2 pi may give a delay near 0 (or near 2 pi / w), so it is
    refined to 1e-8 whatever the others; the smallest delay's crossing is refined to 1e-8 whatever its size."""
    f = [_crossing(wc, k, ph) for wc, k, ph in crossings]
    sw = _FakeSweep(lambda w: [complex(g(w)) for g in f], len(f))
    found, marginal = _unit_crossings(sw, WS, True)
    assert marginal == [] and len(found) == len(crossings)
    smallest = min((ph / wc, wc) for wc, _, ph in crossings if 1e-2 <= ph <= 2 * math.pi - 1e-2) \
        if any(1e-2 <= ph <= 2 * math.pi - 1e-2 for _, _, ph in crossings) else None
    for wc, _, ph in crossings:
        w = min((w for w, _ in found), key=lambda x: abs(x / wc - 1))
        wraps = ph < 1e-2 or ph > 2 * math.pi - 1e-2
        if wraps or (smallest is not None and wc == smallest[1]):
            assert w == pytest.approx(wc, rel=1e-8)
        else:
            assert w == pytest.approx(wc, rel=1e-4)


# ----------------------------------------------------------------------------- not stable at tau = 0
_EVERY = "; s = 0 is a characteristic root for every delay (Delta(0) singular): marginal at best for all tau"


def _expected_at_zero(A0, A1, distributed):
    """The margin-0 result by the documented rules: M0 = A0 + A1 (retarded) / A0 (distributed), its spectral
    abscissa against tol = 1e-9 max(1, ||A0|| + ||A1||) (retarded) / 1e-9 max(1, ||A0||) (distributed)."""
    M0 = A0 if distributed else A0 + A1
    a = float(np.max(np.linalg.eigvals(M0).real))
    tol = _tol_every(A0, A1, 0.0, distributed)
    return M0, a, tol, ("A0" if distributed else "A0 + A1")


def _margin_reported_zero(A0, A1, distributed, every, method):
    """delay_margin's result when it reports 0 without a sweep: no crossing, no frequency, no verification."""
    m = delay_margin(A0, A1, distributed=distributed)
    assert (m.tau, m.stable_at_zero, m.delay_independent, m.crossings, m.method) == (0.0, False, False, (), method)
    assert math.isnan(m.omega) and m.verified_below is None and m.verified_above is None
    assert m.distributed is distributed and m.zero_root_for_every_tau is every
    return m


@pytest.mark.parametrize("A0, A1, distributed, every", [
    (np.array([[0.5]]), np.array([[0.0]]), False, False),
    (np.array([[0.5]]), np.array([[-3.0]]), True, False),
    (np.diag([1.0, 0.0]), np.zeros((2, 2)), False, True),
])
def test_unstable_at_zero_result(A0, A1, distributed, every):
    _, a, tol, what = _expected_at_zero(A0, A1, distributed)
    assert a > tol
    m = _margin_reported_zero(A0, A1, distributed, every, "unstable-at-zero")
    assert m.message == (f"unstable at tau = 0 (rightmost eigenvalue real part {a:.6g} > 0 of {what}, axis tolerance "
                         f"{tol:.3g}); delay margin reported as 0" + (_EVERY if every else ""))


@pytest.mark.parametrize("A0, A1, distributed, every", [
    (np.array([[0.0, 1.0], [-1.0, 0.0]]), np.zeros((2, 2)), False, False),                   # abscissa 0, not singular
    (np.array([[-1e-9, 0.4], [-0.4, -1e-9]]), np.zeros((2, 2)), False, False),                # abscissa = -tol exactly
    (np.array([[1e-9]]), np.array([[0.0]]), False, True),                                    # abscissa = +tol exactly
    (np.array([[-1.5e-9, 1.0], [-1.0, -1.5e-9]]), np.array([[0.0, 1.0], [-1.0, 0.0]]), False, False),  # tol of both
    (np.array([[-1e-3, 1e4], [0.0, -1e-3]]), np.array([[0.0, 0.0], [0.0, 0.0]]), True, True),  # singular, abscissa < 0
    (np.array([[-1e-3, 1e4], [0.0, -1e-3]]), -np.eye(2), True, False),  # A0 singular, A0 + tau A1 not for tau > 0
    (np.array([[-1.0]]), np.array([[1.0]]), False, True),
])
def test_marginal_at_zero_result(A0, A1, distributed, every):
    M0, a, tol, what = _expected_at_zero(A0, A1, distributed)
    singular = bool(np.linalg.svd(M0, compute_uv=False)[-1] <= tol)
    assert -tol <= a <= tol or singular
    m = _margin_reported_zero(A0, A1, distributed, every, "marginal-at-zero")
    assert m.message == (f"marginal at tau = 0 (rightmost eigenvalue real part {a:.6g} of {what} within the axis "
                         f"tolerance {tol:.3g}, or {what} singular): not asymptotically stable, delay margin reported "
                         "as 0" + (_EVERY if every else ""))


def test_a_distributed_system_whose_retarded_sum_is_singular():
    """x' = -x + int_{-tau}^0 x: A0 + A1 = 0, but distributed Delta(0) = -(A0 + tau A1) = 1 - tau is singular only
    at tau = 1 (the real root through s = 0 there): stable at 0, margin 1, not 'every delay'."""
    m = delay_margin([[-1.0]], [[1.0]], distributed=True)
    assert m.stable_at_zero and m.zero_root_for_every_tau is False
    assert m.tau == pytest.approx(1.0, rel=1e-12) and m.omega == 0.0


def test_a_distributed_abscissa_uses_the_tolerance_of_a0_alone():
    """Distributed, at tau = 0 the system is x' = A0 x: abscissa -1.5e-9 < -1e-9 max(1, ||A0||) = -1e-9, so it is
    stable there (the retarded tolerance with ||A1|| = 1 would call it marginal)."""
    A0 = np.array([[-1.5e-9, 1.0], [-1.0, -1.5e-9]])
    m = delay_margin(A0, -np.eye(2), distributed=True, verify=False)
    assert m.stable_at_zero and m.method == "frequency-sweep"


def test_the_general_method_sweeps_a_scalar():
    """method='general' is the reference path: every factor swept, none in closed form."""
    tau, w = _scalar_margin(-1.0, -2.0)
    m = delay_margin([[-1.0]], [[-2.0]], method="general")
    assert m.paths == ("sweep",)
    assert m.tau == pytest.approx(tau, rel=1e-10) and m.omega == pytest.approx(w, rel=1e-10)


@pytest.mark.parametrize("distributed", [False, True])
def test_a_missed_crossing_is_recovered_by_the_scan(distributed, monkeypatch):
    """The sweep's candidate replaced by a delay beyond the margin (as when a crossing is missed): the check just
    below it sees the instability and the margin is recomputed by scanning the rightmost root, to the closed
    form (retarded x' = -x - 2 x(t - tau); distributed x' = -x - 50 int x), verified on both sides."""
    import uavgames.delay.margin as margin

    if distributed:
        a, b = 1.0, 50.0
        w = math.sqrt(2 * b - a * a)
        tau = (2 * math.pi - math.acos((a * a - b) / b)) / w
        A0, A1 = [[-a]], [[-b]]
    else:
        tau, w = _scalar_margin(-1.0, -2.0)
        A0, A1 = [[-1.0]], [[-2.0]]
    real = margin._crossing_candidates

    def wrong(*args, **kwargs):
        cands, note, rng, paths = real(*args, **kwargs)
        return [(2.5 * tau, 0.3 * tau)], note, rng, paths  # (a frequency below the delay: the scan uses the delay)

    monkeypatch.setattr(margin, "_crossing_candidates", wrong)
    m = margin.delay_margin(A0, A1, distributed=distributed)
    assert m.method == "scan" and m.verified_below is True and m.verified_above is True
    assert m.tau == pytest.approx(tau, rel=1e-9) and m.omega == pytest.approx(w, rel=1e-6)
    assert m.crossings == ((2.5 * tau, 0.3 * tau),) and m.stable_at_zero and not m.delay_independent


@pytest.mark.parametrize("distributed", [False, True])
def test_a_delay_independent_result_names_its_method(distributed):
    """x' = -2 x + x(t - tau) (|b| < |a|) / x' = -x + 0 int x: no crossing at any delay."""
    A0, A1 = ([[-1.0]], [[0.0]]) if distributed else ([[-2.0]], [[1.0]])
    m = delay_margin(A0, A1, distributed=distributed)
    assert (m.method, m.distributed, m.delay_independent, m.stable_at_zero) == \
        ("frequency-sweep", distributed, True, True)
    assert math.isinf(m.tau) and math.isnan(m.omega) and m.verified_below is None and m.verified_above is None
