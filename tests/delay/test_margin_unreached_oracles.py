"""delay.margin: the crossing search (tangencies, grid brackets) against sweeps with known crossings (issue 13).

Second pass of the mutation review of delay.margin: the mutants of ``_Crossings.tangencies``,
``grid_brackets`` and ``_unit_crossings`` that the first pass never ran.  Oracles: hand-made sweeps whose
eigenvalue ``mu(w)`` is a given function, so the frequencies with ``|mu| = 1`` are known in closed form
(a narrow double crossing ``|mu| = exp(c (d^2 - ln(w / w0)^2))`` crosses at ``w0 e^{+-d}``; a monotone
``|mu| = (wc / w)^p`` once at ``wc``; ``1 - 0.01 cos^2(pi ln(w / w1) / h)`` touches the circle at every
grid mid-point); and the scalar closed form ``tau* = arccos(-a/b) / sqrt(b^2 - a^2)`` for ``b < -|a|``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from delay_oracles import WS
from delay_oracles import FakeSweep as _FakeSweep
from uavgames.delay import delay_margin
from uavgames.delay.margin import _unit_crossings

H = math.log(WS[1] / WS[0])  # the grid's step in ln w
PH = 0.9  # the argument of every crossing eigenvalue (tau = PH / w)


def _double(w0, d=1e-3, c=100.0):
    """|mu| = exp(c (d^2 - u^2)), u = ln(w / w0): outside the circle only on (w0 e^-d, w0 e^d)."""
    return _FakeSweep(lambda w: [np.exp(1j * PH + c * (d * d - math.log(w / w0) ** 2))], 1)


# ----------------------------------------------------------------------------- tangencies
@pytest.mark.parametrize("batched", [True, False])
@pytest.mark.parametrize("i", [1, 57, 200, len(WS) - 2])
@pytest.mark.parametrize("f", [-0.4, -0.15, 0.2, 0.45])
def test_a_narrow_double_crossing_gives_both_frequencies(i, f, batched):
    """Both crossings (2e-3 apart in ln w, the grid step is 0.023) lie inside the two grid intervals
    beside grid point i: the count is the same at every grid point, only the tangency search (a local
    minimum of ||mu| - 1| at i) can find them.  Both delays are within 2 % of each other: both to 1e-8."""
    w0 = float(WS[i]) * math.exp(f * H)
    d = 1e-3
    found, marginal = _unit_crossings(_double(w0, d), WS, batched)
    assert marginal == []
    assert sorted(w for w, _ in found) == pytest.approx([w0 * math.exp(-d), w0 * math.exp(d)], rel=1e-7)
    for _, mu in found:
        assert mu == pytest.approx(np.exp(1j * PH), abs=1e-6)


@pytest.mark.parametrize("side", [-1, 1])
def test_a_narrow_double_crossing_next_to_a_crossing_two_intervals_away(side):
    """A second eigenvalue |mu_2| = (wc / w)^5 crosses once, steeply, in the grid interval two steps below
    (or, mirrored, above) the narrow pair's grid point i: the count changes there, not beside i, so the
    pair is still searched at i.  Three crossings, each at its frequency."""
    i = 200
    w0 = float(WS[i]) * math.exp(0.2 * side * H)
    wc = float(WS[i - 2]) * math.exp(0.3 * H) if side < 0 else float(WS[i + 2]) * math.exp(-0.3 * H)
    d = 1e-3
    sw = _FakeSweep(lambda w: [_double(w0, d).eig(w)[0], np.exp(2.5j) * (wc / w) ** 5], 2)
    found, marginal = _unit_crossings(sw, WS, True)
    assert marginal == []
    expected = sorted([w0 * math.exp(-d), w0 * math.exp(d), wc])
    assert sorted(w for w, _ in found) == pytest.approx(expected, rel=1e-4)


@pytest.mark.parametrize("batched", [True, False])
@pytest.mark.parametrize("i", [1, 100, len(WS) - 3])
@pytest.mark.parametrize("f", [0.1, 0.3, 0.7, 0.9])
def test_a_single_crossing_is_found_once(i, f, batched):
    """|mu| = (wc / w)^0.2 crosses once, at wc between grid points i and i + 1: one crossing, at wc, not
    a second one from a tangency search next to the change of count."""
    wc = float(WS[i]) * math.exp(f * H)
    sw = _FakeSweep(lambda w: [np.exp(1j * PH) * (wc / w) ** 0.2], 1)
    found, marginal = _unit_crossings(sw, WS, batched)
    assert marginal == []
    assert len(found) == 1
    assert found[0][0] == pytest.approx(wc, rel=1e-7)
    assert found[0][1] == pytest.approx(np.exp(1j * PH), abs=1e-6)


@pytest.mark.parametrize("batched", [True, False])
def test_a_modulus_nearing_the_circle_towards_the_low_end_has_no_crossing(batched):
    """|mu| = 0.97 + 0.02 / (1 + w) < 1 everywhere (closest to 1 at the low end of the grid): no crossing,
    nothing marginal."""
    sw = _FakeSweep(lambda w: [np.exp(1j * PH) * (0.97 + 0.02 / (1 + w))], 1)
    assert _unit_crossings(sw, WS, batched) == ([], [])


@pytest.mark.parametrize("batched", [True, False])
def test_a_modulus_nearing_the_circle_towards_the_high_end_has_no_crossing(batched):
    sw = _FakeSweep(lambda w: [np.exp(1j * PH) * (0.97 + 0.02 * w / (1 + w))], 1)
    assert _unit_crossings(sw, WS, batched) == ([], [])


def test_a_tangency_in_every_grid_interval_is_found():
    """|mu| = 1 - 0.01 cos^2(pi ln(w / ws[0]) / h): the same distance 0.01 to the circle at every grid
    point (a flat sequence of local minima), touching the circle at every mid-point between them.  Each
    interior grid point's search finds one of the two tangencies beside it."""
    ws = np.geomspace(0.1, 10.0, 41)
    h = math.log(ws[1] / ws[0])
    sw = _FakeSweep(lambda w: [np.exp(1j * PH) * (1 - 0.01 * math.cos(math.pi * math.log(w / 0.1) / h) ** 2)], 1)
    found, marginal = _unit_crossings(sw, ws, True)
    mids = np.sqrt(ws[:-1] * ws[1:])
    assert marginal == []
    assert len(found) == len(ws) - 2
    for w, mu in found:
        assert np.min(np.abs(mids / w - 1)) < 1e-5
        assert abs(mu) == pytest.approx(1.0, abs=1e-9)


@pytest.mark.parametrize("side", [-1, 1])
def test_a_touch_beside_a_marginal_grid_point_is_not_searched(side):
    """|mu| = 1 - 2e-3 ln(w / wt)^2 touches the circle at wt, 0.4 grid steps from grid point i, on the side
    of i - 1 (or, mirrored, i + 1): ||mu| - 1| is 1.7e-7 at i, 3.8e-7 at that neighbour (within
    MARGINAL_MODULUS = 1e-6: the rounding band of the boundary case), 2.1e-6 at the other one.  The rule
    of the tangency search: a local minimum with a neighbour inside the band is not searched."""
    i = 180
    wt = float(WS[i]) * math.exp(0.4 * side * H)
    sw = _FakeSweep(lambda w: [np.exp(1j * PH) * (1 - 2e-3 * math.log(w / wt) ** 2)], 1)
    assert _unit_crossings(sw, WS, True) == ([], [])


def test_a_near_miss_is_not_a_tangency():
    """|mu| = 0.999 exp(-100 ln(w / w0)^2): a local minimum of ||mu| - 1| = 1e-3 at w0, never on the circle."""
    w0 = float(WS[150]) * math.exp(0.3 * H)
    sw = _FakeSweep(lambda w: [0.999 * np.exp(1j * PH - 100 * math.log(w / w0) ** 2)], 1)
    assert _unit_crossings(sw, WS, True) == ([], [])


@pytest.mark.parametrize("batched", [True, False])
def test_a_tangency_is_located_to_the_minimizer_tolerance(batched):
    """|mu| = exp(-50 ln(w / w0)^2) touches the circle at w0 (not a grid point): recorded once, at w0."""
    w0 = float(WS[220]) * math.exp(0.37 * H)
    sw = _FakeSweep(lambda w: [np.exp(1j * PH - 50 * math.log(w / w0) ** 2)], 1)
    found, marginal = _unit_crossings(sw, WS, batched)
    assert marginal == [] and len(found) == 1
    assert found[0][0] == pytest.approx(w0, rel=1e-6)
    assert found[0][1] == pytest.approx(np.exp(1j * PH), abs=1e-9)


# ----------------------------------------------------------------------------- grid brackets
@pytest.mark.parametrize("batched", [True, False])
def test_every_change_of_count_on_the_grid_is_bracketed(batched):
    """Two eigenvalues: |mu_1| = (2 / w)^0.3 crosses at w = 2, |mu_2| = (w / 30)^0.5 at w = 30 (the count
    goes 1 -> 0 at 2, 0 -> 1 at 30).  Both found, each with its own eigenvalue."""
    sw = _FakeSweep(lambda w: [np.exp(0.5j) * (2 / w) ** 0.3, np.exp(2.0j) * (w / 30) ** 0.5], 2)
    found, marginal = _unit_crossings(sw, WS, batched)
    assert marginal == []
    got = sorted(found, key=lambda e: e[0])
    assert [w for w, _ in got] == pytest.approx([2.0, 30.0], rel=1e-4)
    assert got[0][1] == pytest.approx(np.exp(0.5j), abs=1e-3)
    assert got[1][1] == pytest.approx(np.exp(2.0j), abs=1e-3)


@pytest.mark.parametrize("batched", [True, False])
def test_crossings_in_the_first_and_last_grid_interval(batched):
    """Crossings inside [ws[0], ws[1]] and [ws[-2], ws[-1]] are bracketed."""
    w_lo = float(np.sqrt(WS[0] * WS[1]))
    w_hi = float(np.sqrt(WS[-2] * WS[-1]))
    sw = _FakeSweep(lambda w: [np.exp(0.5j) * (w_lo / w) ** 0.3, np.exp(2.0j) * (w / w_hi) ** 0.5], 2)
    found, marginal = _unit_crossings(sw, WS, batched)
    assert marginal == []
    assert sorted(w for w, _ in found) == pytest.approx([w_lo, w_hi], rel=1e-4)


@pytest.mark.parametrize("batched", [True, False])
@pytest.mark.parametrize("i", [0, 150, len(WS) - 2])
def test_an_unresolved_bracket_is_marginal_at_its_mid_point(i, batched):
    """|mu| = 1 + 4e-5 ln(wc / w) crosses at wc, the geometric mid-point of grid interval i: within
    MARGINAL_MODULUS = 1e-6 of 1 at both ends of that interval (4.6e-7), beyond it one grid step
    further (1.4e-6).  Not resolved: no crossing, the interval's mid-point is marginal."""
    wc = float(math.sqrt(WS[i] * WS[i + 1]))
    sw = _FakeSweep(lambda w: [np.exp(1j * PH) * (1 + 4e-5 * math.log(wc / w))], 1)
    found, marginal = _unit_crossings(sw, WS, batched)
    assert found == []
    assert marginal == [pytest.approx(wc, rel=1e-12)]


def test_a_sweep_with_no_eigenvalue_has_no_crossing():
    sw = _FakeSweep(lambda w: np.zeros(0), 0)
    assert _unit_crossings(sw, WS, True) == ([], [])


# ----------------------------------------------------------------------------- through delay_margin
@pytest.mark.parametrize("method", ["auto", "general"])
@pytest.mark.parametrize("a,b", [(-1.0, -2.0), (0.5, -3.0), (-0.2, -0.5)])
def test_scalar_margin_against_the_closed_form(a, b, method):
    w = math.sqrt(b * b - a * a)
    tau = math.acos(-a / b) / w
    m = delay_margin([[a]], [[b]], method=method)
    assert m.tau == pytest.approx(tau, rel=1e-8) and m.omega == pytest.approx(w, rel=1e-8)
    assert m.verified_below is True and m.verified_above is True


@pytest.mark.parametrize("method", ["auto", "general"])
@pytest.mark.parametrize("a0,a1", [((1.0, -5.0), (-2.0, 1.0)), ((-1.0, -1.0), (-1.2, 0.9))])
def test_the_scan_fallback_is_verified_on_the_full_system(a0, a1, method, monkeypatch):
    """x' = diag(a0) x + diag(a1) x(t - tau), retarded: the first factor has the closed-form margin
    arccos(-a/b) / sqrt(b^2 - a^2), the second (|b| < -a) is stable for every delay.  In the first system
    neither A0 nor A1 is Hurwitz alone; in the second the distributed system with the same matrices is
    unstable at that delay (a real root through s = 0 at tau = 1 / 0.9).  The sweep's candidate is
    replaced by one beyond the margin (a missed crossing): the scan must find the closed-form margin,
    verified stable just below it and unstable just above."""
    import uavgames.delay.margin as margin

    (a, _), (b, _) = a0, a1
    w = math.sqrt(b * b - a * a)
    tau = math.acos(-a / b) / w
    real = margin._crossing_candidates

    def wrong(*args, **kwargs):
        cands, note, rng, paths = real(*args, **kwargs)
        return [(2.5 * tau, 0.3 * w)], note, rng, paths

    monkeypatch.setattr(margin, "_crossing_candidates", wrong)
    m = margin.delay_margin(np.diag(a0), np.diag(a1), method=method)
    assert m.method == "scan" and m.verified_below is True and m.verified_above is True
    assert m.tau == pytest.approx(tau, rel=1e-9) and m.omega == pytest.approx(w, rel=1e-6)


def test_a_root_that_touches_the_axis_and_returns_is_named():
    """x' = A0 x - x(t - tau), A0 = [[-1, 3], [-3, -1]]: the pair lam = -1 + 3j, mu = -1 with |mu| = |Re lam|.
    |j w - lam| >= 1 = |mu| with equality only at w = 3, so a root reaches the axis only at s = 3j, for
    e^{-3 j tau} = -1, tau = pi / 3, and no root is ever in the right half-plane: verified stable below,
    not unstable above, and the message says so (the reference method sweeps it)."""
    m = delay_margin([[-1.0, 3.0], [-3.0, -1.0]], -np.eye(2), method="general")
    assert m.tau == pytest.approx(math.pi / 3, rel=1e-6) and m.omega == pytest.approx(3.0, rel=1e-6)
    assert m.verified_below is True and m.verified_above is False
    assert m.message == (f"first crossing at tau = {m.tau:.6g} s, w = {m.omega:.6g} rad/s"
                         " (the root touches the axis and returns: no change of stability there)")


def test_an_unverified_first_crossing_has_nothing_appended():
    tau, w = math.acos(-0.5) / math.sqrt(3.0), math.sqrt(3.0)  # x' = -x - 2 x(t - tau)
    m = delay_margin([[-1.0]], [[-2.0]], verify=False)
    assert m.verified_below is None and m.verified_above is None
    assert m.stable_at_zero is True and m.delay_independent is False and m.distributed is False
    assert m.tau == pytest.approx(tau, rel=1e-9)
    assert m.message == f"first crossing at tau = {m.tau:.6g} s, w = {w:.6g} rad/s"
