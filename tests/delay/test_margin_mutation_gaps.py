"""delay.margin: gaps found by mutation testing (issue 13 part 2).

Oracles are independent of the code under test: closed forms of the scalar equations,
``det(j w I - A0 - z A1)`` as a polynomial in ``z`` (numpy.roots + brentq on ``|z| = 1``),
residuals of the characteristic equation, and hand-made sweeps whose crossings are known.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from delay_oracles import WS
from delay_oracles import FakeSweep as _FakeSweep
from uavgames.delay import delay_margin
from uavgames.delay.margin import MARGINAL_MODULUS, _polish_crossing, _scan_margin, _unit_crossings


# ----------------------------------------------------------------------------- oracles
def _dist_scalar(a, b):
    """x' = -a x - b int_{-tau}^0 x: w^2 = 2 b - a^2, tau = (2 pi - arccos((a^2 - b)/b)) / w."""
    w = math.sqrt(2 * b - a * a)
    return (2 * math.pi - math.acos((a * a - b) / b)) / w, w


def _z_roots(A0, A1, w):
    """Roots z of the quadratic det(M - z N) = c2 z^2 + c1 z + c0, M = j w I - A0, N = A1 (2 x 2),
    by the quadratic formula; w may be an array (roots along the last axis)."""
    w = np.asarray(w, dtype=float)[..., None, None]
    M = 1j * w * np.eye(2) - A0
    N = A1
    c2 = N[0, 0] * N[1, 1] - N[0, 1] * N[1, 0] + 0j * w[..., 0, 0]
    c1 = -(M[..., 0, 0] * N[1, 1] + M[..., 1, 1] * N[0, 0]) + (M[..., 0, 1] * N[1, 0] + M[..., 1, 0] * N[0, 1])
    c0 = M[..., 0, 0] * M[..., 1, 1] - M[..., 0, 1] * M[..., 1, 0]
    sq = np.sqrt(c1 * c1 - 4 * c2 * c0)
    return np.stack([(-c1 + sq) / (2 * c2), (-c1 - sq) / (2 * c2)], axis=-1)


def _retarded_2x2_crossings(A0, A1):
    """Every (tau, w): s = j w is a root at tau (first branch), from sign changes of
    g(w) = prod(|z_i(w)| - 1) on a fine grid, refined by brentq."""
    def g(w):
        return float(np.prod(np.abs(_z_roots(A0, A1, w)) - 1.0))
    assert abs(np.linalg.det(A1)) > 0.1  # a true quadratic in z
    ws = np.geomspace(1e-3, 50.0, 20001)
    gs = np.prod(np.abs(_z_roots(A0, A1, ws)) - 1.0, axis=-1)
    out = []
    for i in np.flatnonzero(np.sign(gs[:-1]) != np.sign(gs[1:])):
        w = brentq(g, ws[i], ws[i + 1], xtol=1e-15, rtol=1e-15)
        z = _z_roots(A0, A1, w)
        k = int(np.argmin(np.abs(np.abs(z) - 1.0)))
        out.append(((-np.angle(z[k])) % (2 * math.pi) / w, w))
    return sorted(out)


def _residual(A0, A1, tau, w, distributed=False):
    s = 1j * w
    c = (1 - np.exp(-s * tau)) / s if distributed else np.exp(-s * tau)
    D = s * np.eye(A0.shape[0]) - A0 - c * A1
    return np.linalg.svd(D, compute_uv=False)[-1]


# ----------------------------------------------------------------------------- to_dict
def test_to_dict_of_a_finite_margin_has_every_field():
    """x' = -x - 2 x(t - tau): w = sqrt(3), tau = arccos(-1/2) / w = (2 pi / 3) / sqrt(3)."""
    m = delay_margin([[-1.0]], [[-2.0]])
    d = m.to_dict()
    w = math.sqrt(3.0)
    assert set(d) == {"delay_margin_s", "omega", "stable_at_zero", "delay_independent", "crossings",
                      "verified_below", "verified_above", "method", "distributed", "message",
                      "zero_root_for_every_tau"}
    assert d["delay_margin_s"] == pytest.approx(2 * math.pi / 3 / w, rel=1e-12)
    assert d["omega"] == pytest.approx(w, rel=1e-12)
    assert d["stable_at_zero"] is True and d["delay_independent"] is False
    assert d["crossings"] == [[m.tau, m.omega]] and isinstance(d["crossings"][0], list)
    assert d["verified_below"] is True and d["verified_above"] is True
    assert d["method"] == "frequency-sweep" and d["distributed"] is False
    assert d["message"] == m.message and d["zero_root_for_every_tau"] is False
    json.dumps(d, allow_nan=False)


def test_to_dict_of_delay_independent_and_every_tau_cases():
    d = delay_margin([[-2.0]], [[1.0]]).to_dict()  # |b| < a: no crossing
    assert d["delay_margin_s"] is None and d["omega"] is None and d["delay_independent"] is True
    assert d["crossings"] == []
    d = delay_margin([[-1.0]], [[1.0]]).to_dict()  # A0 + A1 = 0: s = 0 a root for every tau
    assert d["zero_root_for_every_tau"] is True and d["delay_margin_s"] == 0.0 and d["omega"] is None
    assert d["method"] == "marginal-at-zero"
    d = delay_margin([[-1.0]], [[2.0]], distributed=True).to_dict()  # det(A0 + tau A1) = 0 at 1/2
    assert d["omega"] == 0.0 and d["distributed"] is True


# ----------------------------------------------------------------------------- hand-made sweeps


@pytest.mark.parametrize("batched", [True, False])
def test_two_eigenvalues_crossing_at_one_frequency_are_both_recorded(batched):
    """|mu_1| = |mu_2| = 2 / (1 + w): both leave the unit circle at w = 1, with their own phases."""
    a, b = 0.5, 1.2
    sw = _FakeSweep(lambda w: [2 / (1 + w) * np.exp(1j * a), 2 / (1 + w) * np.exp(1j * b)], 2)
    found, marginal = _unit_crossings(sw, WS, batched)
    assert marginal == []
    assert len(found) == 2
    for w, _ in found:
        assert w == pytest.approx(1.0, rel=1e-7)
    assert sorted(np.angle(mu) for _, mu in found) == pytest.approx([a, b], abs=1e-7)


@pytest.mark.parametrize("batched", [True, False])
def test_a_tangency_is_recorded_with_the_eigenvalue_on_the_circle(batched):
    """|mu(w)| = 1 / (1 + 0.5 ln(w / 2)^2) touches the unit circle at w = 2 without crossing it; the
    other eigenvalue (modulus 1.9, listed first) stays outside and is not the one recorded."""
    ph = 0.7
    sw = _FakeSweep(lambda w: [-1.9, np.exp(1j * ph) / (1 + 0.5 * math.log(w / 2) ** 2)], 2)
    found, marginal = _unit_crossings(sw, WS, batched)
    assert marginal == []
    assert len(found) == 1
    w, mu = found[0]
    assert w == pytest.approx(2.0, rel=1e-4)
    assert mu == pytest.approx(np.exp(1j * ph), abs=1e-8)


@pytest.mark.parametrize("other", [0.5, 3.0])
def test_a_crossing_within_the_marginal_modulus_is_not_counted(other):
    """|mu_1| = 1 + 1e-8 (1 - w) crosses 1 at w = 1 but stays within MARGINAL_MODULUS = 1e-6 of 1:
    unresolved, reported as marginal.  The other eigenvalue (inside or outside the circle, far from
    it) must not make the bracket count as resolved."""
    assert MARGINAL_MODULUS == 1e-6
    sw = _FakeSweep(lambda w: [1 + 1e-8 * (1 - w), other], 2)
    found, marginal = _unit_crossings(sw, WS, True)
    assert found == []
    assert len(marginal) == 1 and marginal[0] == pytest.approx(1.0, rel=0.02)


def test_a_resolved_crossing_next_to_a_far_eigenvalue_is_found():
    """The same layout with |mu_1| = 2 / (1 + w) (resolved): one crossing at w = 1, mu_1 = e^{j 0.4}."""
    sw = _FakeSweep(lambda w: [2 / (1 + w) * np.exp(0.4j), 3.0], 2)
    found, marginal = _unit_crossings(sw, WS, True)
    assert marginal == [] and len(found) == 1
    assert found[0][0] == pytest.approx(1.0, rel=1e-7)
    assert found[0][1] == pytest.approx(np.exp(0.4j), abs=1e-7)


# ----------------------------------------------------------------------------- swept factors, polished
@pytest.mark.parametrize("method", ["auto", "general"])
@pytest.mark.parametrize("a, b", [(1.0, 0.6), (1.0, 50.0)])
def test_scalar_distributed_margin_is_polished_for_low_frequency_and_short_delay(a, b, method):
    """(1, 0.6): w = sqrt(0.2) < 1; (1, 50): tau = 0.336 < 1; both to the closed form at 1e-11."""
    tau, w = _dist_scalar(a, b)
    m = delay_margin([[-a]], [[-b]], distributed=True, method=method)
    assert m.tau == pytest.approx(tau, rel=1e-11)
    assert m.omega == pytest.approx(w, rel=1e-11)
    assert m.method == "frequency-sweep" and m.verified_below and m.verified_above


@pytest.mark.parametrize("method", ["auto", "general"])
def test_every_crossing_of_a_diagonal_distributed_system_is_listed(method):
    """diag: crossings (0.336 s, 9.95 rad/s) and (12.2 s, 0.447 rad/s); the margin the smaller, the
    other an estimate to about 1e-4 (not polished)."""
    A0, A1 = np.diag([-1.0, -1.0]), np.diag([-0.6, -50.0])
    m = delay_margin(A0, A1, distributed=True, method=method)
    exp = sorted([_dist_scalar(1.0, 0.6), _dist_scalar(1.0, 50.0)])
    assert len(m.crossings) == 2
    assert m.tau == pytest.approx(exp[0][0], rel=1e-11)
    assert m.crossings[1][0] == pytest.approx(exp[1][0], rel=1e-3)
    assert m.crossings[1][1] == pytest.approx(exp[1][1], rel=1e-3)


RETARDED_2X2 = [
    (np.array([[-1.0, 2.0], [0.0, -2.0]]), np.array([[0.3, 0.0], [-1.5, -0.5]])),
    (np.array([[-1.0, 2.0], [0.0, -2.0]]), np.array([[-0.5, 0.0], [-3.0, -1.5]])),
]


@pytest.mark.parametrize("method", ["auto", "general"])
@pytest.mark.parametrize("case", range(len(RETARDED_2X2)))
def test_non_commuting_retarded_margin_against_the_z_polynomial(case, method):
    """A0, A1 do not commute (the swept path): the margin is the smallest delay of the crossings of
    det(j w I - A0 - z A1) = 0 with |z| = 1, found without the code under test."""
    A0, A1 = RETARDED_2X2[case]
    assert not np.allclose(A0 @ A1, A1 @ A0)
    exp = _retarded_2x2_crossings(A0, A1)
    assert exp, "oracle found no crossing"
    tau, w = exp[0]
    assert _residual(A0, A1, tau, w) < 1e-10
    m = delay_margin(A0, A1, method=method, verify=method == "auto")  # (the general path's roots are slow)
    assert m.paths == ("sweep",)
    assert m.tau == pytest.approx(tau, rel=1e-10)
    assert m.omega == pytest.approx(w, rel=1e-10)
    assert len(m.crossings) == len(exp)
    assert m.verified_below is (True if method == "auto" else None)


# ----------------------------------------------------------------------------- the polish on its own
def test_polish_returns_the_input_where_it_does_not_apply():
    A0, A1 = np.array([[-1.0]]), np.array([[-50.0]])
    for tau0, w0 in [(0.3, 0.0), (0.3, -1.0), (0.0, 9.0), (-0.3, 9.0), (math.inf, 9.0), (math.nan, 9.0)]:
        t, w = _polish_crossing(A0, A1, True, tau0, w0)
        assert (t, w) == (tau0, w0) or (math.isnan(t) and math.isnan(tau0) and w == w0)


@pytest.mark.parametrize("rel", [1e-3, 1e-6])
def test_polish_moves_a_perturbed_crossing_onto_the_axis(rel):
    """Started 1e-3 / 1e-6 off, the secant iteration lands on the closed form."""
    tau, w = _dist_scalar(1.0, 50.0)
    t, ww = _polish_crossing(np.array([[-1.0]]), np.array([[-50.0]]), True, tau * (1 + rel), w * (1 - rel))
    assert t == pytest.approx(tau, rel=1e-12) and ww == pytest.approx(w, rel=1e-12)
    if rel > 1e-6:
        return
    tau, w = 2 * math.pi / 3 / math.sqrt(3.0), math.sqrt(3.0)  # retarded x' = -x - 2 x(t - tau)
    t, ww = _polish_crossing(np.array([[-1.0]]), np.array([[-2.0]]), False, tau * (1 + rel), w * (1 + rel))
    assert t == pytest.approx(tau, rel=1e-12) and ww == pytest.approx(w, rel=1e-12)


def test_polish_does_not_jump_to_a_far_crossing():
    """Started 5 % off (beyond the 1 % window), the input comes back unchanged."""
    tau, w = _dist_scalar(1.0, 50.0)
    t0, w0 = tau * 1.05, w
    assert _polish_crossing(np.array([[-1.0]]), np.array([[-50.0]]), True, t0, w0) == (t0, w0)


# ----------------------------------------------------------------------------- the scan fallback
def test_scan_finds_the_margin_of_the_pure_delay_equation():
    """x' = -x(t - tau): margin pi / 2 at w = 1 (a scan on [0, 2.5] and bisection)."""
    tau, w, how = _scan_margin(np.array([[0.0]]), np.array([[-1.0]]), False, 2.5, math.nan, "frequency-sweep")
    assert how == "scan"
    assert tau == pytest.approx(math.pi / 2, rel=1e-10) and tau >= math.pi / 2 - 1e-12
    assert w == pytest.approx(1.0, rel=1e-8)


@pytest.mark.parametrize("how", ["auto", "general"])
def test_scan_finds_the_distributed_margin(how):
    tau0, w0 = _dist_scalar(1.0, 50.0)
    tau, w, m = _scan_margin(np.array([[-1.0]]), np.array([[-50.0]]), True, 1.0, math.nan, "x", how)
    assert m == "scan"
    assert tau == pytest.approx(tau0, rel=1e-9) and w == pytest.approx(w0, rel=1e-6)


def test_scan_whose_first_point_is_already_unstable_bisects_from_zero():
    """x' = -2 x(t - tau): margin pi / 4 at w = 2; scanning [0, 47.1] (first point 1.18 > pi / 4) must
    bisect on [0, 1.18]."""
    tau, w, how = _scan_margin(np.array([[0.0]]), np.array([[-2.0]]), False, 47.1, math.nan, "frequency-sweep")
    assert how == "scan" and tau == pytest.approx(math.pi / 4, rel=1e-10) and w == pytest.approx(2.0, rel=1e-8)


def test_scan_below_the_margin_returns_its_input():
    assert _scan_margin(np.array([[0.0]]), np.array([[-1.0]]), False, 1.5, 7.0, "frequency-sweep") == \
        (1.5, 7.0, "frequency-sweep")


# ----------------------------------------------------------------------------- closed-form frequency cut
@pytest.mark.parametrize("a, w, crosses, rng", [(0.5, 1.3e-6, True, ""), (0.5, 0.7e-6, False, "[1.05e-06, 1.05]"),
                                                 (1.0, 2.5e-6, True, ""), (1.0, 1.5e-6, False, "[2.1e-06, 2.1]")])
def test_closed_form_crossings_below_the_resolution_are_skipped(a, w, crosses, rng):
    """x' = -a x - b x(t - tau), b = sqrt(a^2 + w^2): the crossing is at w (|j w + a| = b).  The pair's
    crossings below 1e-6 * 1.05 (|lam| + |mu|) (1.05e-6 for a = 0.5, 2.1e-6 for a = 1) are not resolved:
    above the cut the margin is arccos(-a / b) / w, below it the system is reported delay independent."""
    b = math.sqrt(a * a + w * w)
    w = math.sqrt(b * b - a * a)
    m = delay_margin([[-a]], [[-b]], verify=False)
    if crosses:
        assert m.tau == pytest.approx(math.acos(-a / b) / w, rel=1e-9)
        assert m.omega == pytest.approx(w, rel=1e-9)
    else:
        assert m.delay_independent and math.isinf(m.tau)
        assert rng in m.message


def test_a_crossing_in_the_last_grid_interval_is_found():
    """|mu| = 2 w_c / (w_c + w) crosses 1 at w_c = 99.5, between the last two grid points (97.7, 100)."""
    assert WS[-2] < 99.5 < WS[-1]
    sw = _FakeSweep(lambda w: [2 * 99.5 / (99.5 + w) * np.exp(0.3j)], 1)
    found, marginal = _unit_crossings(sw, WS, True)
    assert marginal == [] and len(found) == 1
    assert found[0][0] == pytest.approx(99.5, rel=1e-7)


@pytest.mark.parametrize("where", ["first", "middle"])
def test_the_marginal_test_uses_the_two_ends_of_its_own_grid_interval(where):
    """A crossing at the geometric midpoint of a grid interval whose |mu| - 1 stays below 1e-6 at both ends
    of that interval (unresolved), but not at the grid points farther away."""
    i = 0 if where == "first" else int(np.searchsorted(WS, 1.0))
    wc = math.sqrt(WS[i] * WS[i + 1])
    s = 2e-7 if where == "first" else 4e-5  # slope of |mu| in ln w
    sw = _FakeSweep(lambda w: [1 - s * math.log(w / wc)], 1)
    assert abs(abs(sw.eig(WS[i])[0]) - 1) < 1e-6 and abs(abs(sw.eig(WS[i + 1])[0]) - 1) < 1e-6
    far = WS[-1] if where == "first" else WS[i + 2]
    assert abs(abs(sw.eig(far)[0]) - 1) > 1e-6
    found, marginal = _unit_crossings(sw, WS, True)
    assert found == [] and marginal == [pytest.approx(wc, rel=1e-12)]


def test_a_double_crossing_inside_one_grid_interval_is_found():
    """|mu| = 1.001 / (1 + 50 ln(w/2)^2) exceeds 1 only for |ln(w/2)| < sqrt(0.001/50) (inside one grid
    interval), so the grid counts never change; the crossings w = 2 exp(+-0.00447) are found by the
    search at the local minimum of ||mu| - 1|, each with |mu| = 1 to 1e-9."""
    u = math.sqrt(0.001 / 50)
    w1, w2 = 2 * math.exp(-u), 2 * math.exp(u)
    sw = _FakeSweep(lambda w: [1.001 / (1 + 50 * math.log(w / 2) ** 2) * np.exp(0.9j), 0.2], 2)
    assert all(sw.eig(w)[0].__abs__() < 1 for w in WS)
    found, marginal = _unit_crossings(sw, WS, True)
    assert marginal == [] and found
    for w, mu in found:
        assert min(abs(w / w1 - 1), abs(w / w2 - 1)) < 1e-6
        assert abs(abs(mu) - 1) < 1e-6 and np.angle(mu) == pytest.approx(0.9, abs=1e-9)


@pytest.mark.parametrize("verify", [False, True])
def test_a_narrow_double_crossing_of_a_distributed_pair_gives_the_first_crossing(verify):
    """Regression (a bug found here): x' = A0 x + c int x, A0 = [[-a, 1], [-1, -a]], a = 0.03, c = -0.0319.
    Per eigenvalue lam = -a + j: at s = j w, e^{-j w tau} = z = 1 + (w^2 + j w lam) / c, and |z| = 1 is
    the cubic w^3 - 2 w^2 + (|lam|^2 + 2 c) w - 2 c = 0 (see test_margin_first_crossing), with two roots
    1.0226, 1.0375 within 1.5 % (one grid interval).  The margin is the smaller tau of the two, 4.33 s;
    the sweep used to land on the outer side of the crossing pair and report 53.2 s (verify=False) or
    need the scan fallback (verify=True)."""
    a, c = 0.03, -0.0319
    lam = complex(-a, 1.0)
    ws = sorted(x.real for x in np.roots([1.0, -2.0, abs(lam) ** 2 + 2 * c, -2 * c]) if abs(x.imag) < 1e-12)
    exp = sorted(((-np.angle(1 + (w * w + 1j * w * lam) / c)) % (2 * math.pi) / w, w) for w in ws if w > 0.5)
    A0, A1 = np.array([[-a, 1.0], [-1.0, -a]]), c * np.eye(2)
    for tau, w in exp:
        assert _residual(A0, A1, tau, w, distributed=True) < 1e-12
    m = delay_margin(A0, A1, distributed=True, verify=verify)
    assert m.method == "frequency-sweep"
    assert m.tau == pytest.approx(exp[0][0], rel=1e-10) and m.omega == pytest.approx(exp[0][1], rel=1e-10)
    got = sorted(cr for cr in m.crossings if cr[1] > 0.5)
    assert len(got) == 2 and got[1] == pytest.approx(exp[1], rel=1e-3)


@pytest.mark.parametrize("index", [1, len(WS) - 2])
def test_a_tangency_next_to_either_end_of_the_grid_is_recorded(index):
    """|mu(w)| = 1 / (1 + 0.5 ln(w / w0)^2) touches the unit circle at the second / second-to-last grid point."""
    w0 = float(WS[index])
    sw = _FakeSweep(lambda w: [np.exp(0.4j) / (1 + 0.5 * math.log(w / w0) ** 2)], 1)
    found, marginal = _unit_crossings(sw, WS, True)
    assert marginal == [] and len(found) == 1
    assert found[0][0] == pytest.approx(w0, rel=1e-4) and found[0][1] == pytest.approx(np.exp(0.4j), abs=1e-8)


def test_closed_form_path_and_a_given_frequency_range():
    """x' = -x - 2 x(t - tau) (one pair, closed form): crossing at w = sqrt(3).  A range that excludes it
    (omega_max below, omega_min above) finds no crossing; one that includes it finds the margin."""
    w = math.sqrt(3.0)
    m = delay_margin([[-1.0]], [[-2.0]])
    assert m.paths == ("closed-form",)
    assert m.tau == pytest.approx(2 * math.pi / 3 / w, rel=1e-12)
    for lo, hi in [(None, 0.9 * w), (1.1 * w, None), (1.1 * w, 10.0)]:
        r = delay_margin([[-1.0]], [[-2.0]], omega_min=lo, omega_max=hi, verify=False)
        assert r.delay_independent and math.isinf(r.tau) and r.paths == ("closed-form",)
    for lo, hi in [(0.9 * w, None), (None, 1.1 * w), (0.5 * w, 2.0 * w)]:
        r = delay_margin([[-1.0]], [[-2.0]], omega_min=lo, omega_max=hi, verify=False)
        assert r.tau == pytest.approx(2 * math.pi / 3 / w, rel=1e-12)
