"""delay.roots: candidate refinement, clusters of multiple roots, grouping and level matching, against
independent oracles (issue 13: mutation testing of the math core).

Oracles: the scalar DDE ``s = a + b e^{-s tau}``, roots ``a + W_k(b tau e^{-a tau}) / tau``
(scipy.special.lambertw); the double root ``s = -1`` of ``a = 0, b = -1/e, tau = 1`` (by construction);
near it, ``b = -(1 -+ d)/e`` splits it into two close real roots (located by brentq) or a close
complex pair; a defective root of multiplicity 3 of a Jordan chain (``A0 = -I + N``, ``A1 = -0.5 I``:
``det Delta = f(s)^3`` with ``f`` the scalar factor).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import lambertw

import uavgames.delay.roots as R

EPS = np.finfo(float).eps


def lw(a, b, tau, k):
    return complex(a + lambertw(b * tau * np.exp(-a * tau), k) / tau)


def char(a, b, tau=1.0, distributed=False):
    return R._Char(np.array([[float(a)]]), np.array([[float(b)]]), tau, distributed)


def f_scalar(s, a, b, tau=1.0):
    return s - a - b * np.exp(-s * tau)


A, B = -1.0, -2.0  # s = -1 - 2 e^{-s}: complex roots only
ROOTS = [lw(A, B, 1.0, k) for k in range(8)]  # Im > 0, real parts descending


def _candidates(roots, pert=1e-3):
    up = [z + pert * (1 + 1j) for z in roots]
    return np.array(up + [z.conjugate() for z in up])


# ----------------------------------------------------------------------------- _newton_candidates
def test_candidates_count_one_takes_the_rightmost_pair_only():
    acc, dropped = R._newton_candidates(char(A, B), _candidates(ROOTS), 1)
    assert dropped == 0 and len(acc) == 1
    z, step = acc[0]
    assert abs(z - ROOTS[0]) <= 4 * EPS * (1 + abs(z)) and z.imag > 0
    assert 0 <= step < 1e-14


@pytest.mark.parametrize("count, n", [(2, 1), (3, 2), (4, 2), (5, 3), (7, 4)])
def test_candidates_count_complex_roots_as_pairs(count, n):
    """Each upper root stands for its pair: count roots need ceil(count / 2) upper roots; the next one
    (more than 5 % to the left) stops the loop."""
    acc, dropped = R._newton_candidates(char(A, B), _candidates(ROOTS), count)
    assert dropped == 0 and len(acc) == n
    for (z, _), r in zip(acc, ROOTS):
        assert abs(z - r) <= 4 * EPS * (1 + abs(r))


def test_candidates_in_any_order_are_tried_right_to_left():
    cand = _candidates(ROOTS)[::-1].copy()
    rng = np.random.default_rng(3)
    rng.shuffle(cand)
    acc, dropped = R._newton_candidates(char(A, B), cand, 3)
    assert dropped == 0 and [abs(z - r) < 1e-13 for (z, _), r in zip(acc, ROOTS[:2])] == [True, True]
    assert len(acc) == 2


def test_candidates_close_in_real_part_are_all_kept():
    """Two real roots within 5 % of the count-th: both are taken, though one pair already counts."""
    # diag(-1 - 2 e^{-s}, ...) shifted: f(s) = (s - a - b e^{-s}) for two scalars in a 2 x 2 block
    a2 = A - 0.02
    A0 = np.diag([A, a2])
    A1 = np.diag([B, B])
    ch = R._Char(A0, A1, 1.0, False)
    r2 = lw(a2, B, 1.0, 0)
    cand = _candidates([ROOTS[0], r2, ROOTS[1]])
    acc, dropped = R._newton_candidates(ch, cand, 1)
    got = sorted((z for z, _ in acc), key=lambda z: -z.real)
    assert len(got) == 2 and abs(got[0] - ROOTS[0]) < 1e-13 and abs(got[1] - r2) < 1e-13


def test_lower_half_candidates_are_skipped_and_tiny_negative_imag_is_real():
    a, b = -1.0, 0.2
    r = brentq(lambda s: f_scalar(s, a, b), -2.0, 0.0, xtol=1e-15)
    acc, dropped = R._newton_candidates(char(a, b), np.array([r + 0.01 - 1e-12j]), 1)
    assert dropped == 0 and len(acc) == 1 and acc[0][0].imag == 0.0 and abs(acc[0][0] - r) < 1e-14
    # a real root counts once: with count 2 the next candidate is tried
    acc, _ = R._newton_candidates(char(A, B), np.array([ROOTS[0].conjugate()]), 1)
    assert acc == []


def test_real_candidate_with_a_small_imaginary_part_starts_on_the_axis():
    """Near the double root of a = 0, b = -(1 - d)/e two real roots lie 1e-3 apart; a candidate
    between them with Im = 1e-10 starts on the real axis and lands on a real root."""
    d = 1.25e-7
    b = -(1 - d) / np.e
    lo = brentq(lambda s: f_scalar(s, 0.0, b), -1.1, -1.0, xtol=1e-16)
    hi = brentq(lambda s: f_scalar(s, 0.0, b), -1.0, -0.9, xtol=1e-16)
    acc, dropped = R._newton_candidates(char(0.0, b), np.array([hi + 1e-5 + 1e-10j, lo - 1e-5 + 1e-10j]), 2)
    zs = [z for z, _ in acc]
    assert dropped == 0 and len(zs) == 2
    assert all(z.imag == 0.0 for z in zs)
    assert abs(zs[0] - hi) < 1e-12 and abs(zs[1] - lo) < 1e-12


def test_a_root_found_from_below_is_mirrored_to_the_upper_half():
    """A candidate just above the axis (Im 1e-6, not snapped) of a system whose root there is complex
    with a tiny imaginary part: whatever half Newton ends in, the root is stored with Im >= 0."""
    b = -(1 + 1e-9) / np.e
    r = lw(0.0, b, 1.0, 0)
    assert 0 < r.imag < 1e-3
    for start in (complex(r.real, 1e-6), complex(r.real + 1e-5, 2e-6)):
        acc, dropped = R._newton_candidates(char(0.0, b), np.array([start]), 1)
        assert len(acc) == 1 and dropped == 0
        z = acc[0][0]
        assert z.imag >= 0
        assert abs(abs(f_scalar(z, 0.0, b))) < 1e-12


def test_a_conjugate_candidate_that_lands_below_is_mirrored():
    acc, dropped = R._newton_candidates(char(A, B), np.array([ROOTS[0].conjugate() + 2e-9j]), 1)
    # Im = -Im(r0) + 2e-9 < -1e-9 (1 + |c|): skipped as the mirror of its conjugate
    assert acc == [] and dropped == 0


def test_imag_below_1e_12_is_snapped_to_the_axis():
    """A real root reached from a complex start: Im of the result is exactly 0."""
    a, b = -1.0, 0.2
    r = brentq(lambda s: f_scalar(s, a, b), -2.0, 0.0, xtol=1e-15)
    acc, _ = R._newton_candidates(char(a, b), np.array([complex(r + 0.01, 1e-3)]), 1)
    assert len(acc) == 1 and acc[0][0].imag == 0.0 and abs(acc[0][0].real - r) < 1e-14


def test_far_candidates_are_dropped_and_tries_are_capped():
    """Candidates at Re = 50..109 on the axis: Newton jumps to the far-left real structure (drift
    0.1 (1 + |c|) exceeded) and they are dropped; at most 6 count + 40 are tried."""
    junk = [50.0 + k for k in range(60)][::-1]
    acc, dropped = R._newton_candidates(char(A, B), np.array(junk + [ROOTS[0]]), 1)
    assert acc == [] and dropped == 46
    acc, dropped = R._newton_candidates(char(A, B), np.array(junk + [ROOTS[0]]), 2)
    assert acc == [] and dropped == 52
    acc, dropped = R._newton_candidates(char(A, B), np.array(junk[-45:] + [ROOTS[0]]), 1)
    assert dropped == 45 and len(acc) == 1 and abs(acc[0][0] - ROOTS[0]) < 1e-13


def test_a_candidate_that_converges_elsewhere_is_dropped():
    """A candidate 1.5 from the rightmost root (drift allowed 0.1 (1 + |c|) = 0.35)."""
    c = ROOTS[0] + 1.5
    acc, dropped = R._newton_candidates(char(A, B), np.array([c]), 1)
    assert acc == [] and dropped == 1
    # within the drift it is kept
    c = ROOTS[0] + 0.2
    acc, dropped = R._newton_candidates(char(A, B), np.array([c]), 1)
    assert dropped == 0 and abs(acc[0][0] - ROOTS[0]) < 1e-13


def test_the_stop_rule_is_five_percent_below_the_count_th_root():
    """count 1, the rightmost root r0 (Re -0.0925) accepted; a root of another factor at
    Re r0 - 0.05 (1 + |Re r0|) + 0.002 is tried, one at - 0.002 is not."""
    kth = ROOTS[0].real
    for shift, kept in [(0.05 * (1 + abs(kth)) - 0.002, True), (0.05 * (1 + abs(kth)) + 0.002, False)]:
        a2 = brentq(lambda a: lw(a, B, 1.0, 0).real - (kth - shift), A - 1.0, A)
        ch = R._Char(np.diag([A, a2]), np.diag([B, B]), 1.0, False)
        r2 = lw(a2, B, 1.0, 0)
        acc, _ = R._newton_candidates(ch, np.array([ROOTS[0], r2]), 1)
        assert len(acc) == (2 if kept else 1)


def test_a_candidate_with_a_large_residual_is_dropped(monkeypatch):
    monkeypatch.setattr(R, "_ACCEPT_RESIDUAL", -1.0)
    acc, dropped = R._newton_candidates(char(A, B), _candidates(ROOTS[:2]), 2)
    assert acc == [] and dropped == 2


# ----------------------------------------------------------------------------- _resolve_clusters
def test_singletons_pass_through():
    zs = [ROOTS[0], ROOTS[1], ROOTS[2]]
    upper, dropped = R._resolve_clusters(char(A, B), zs)
    assert upper == zs and dropped == 0


def test_two_candidates_on_one_simple_root_become_one():
    zs = [ROOTS[0], ROOTS[0] + 1e-9, ROOTS[1]]
    upper, dropped = R._resolve_clusters(char(A, B), zs)
    assert dropped == 1 and len(upper) == 2
    assert abs(upper[0] - ROOTS[0]) < 1e-13 and upper[1] == ROOTS[1]


def test_a_double_root_is_repeated_at_the_contour_centroid():
    ch = char(0.0, -1.0 / np.e)
    upper, dropped = R._resolve_clusters(ch, [complex(-1 - 1e-8, 0), complex(-1 + 1e-8, 0)])
    assert dropped == 0 and len(upper) == 2
    assert all(abs(z + 1) < 1e-12 and z.imag == 0.0 for z in upper)


def test_three_candidates_on_a_double_root_drop_one():
    ch = char(0.0, -1.0 / np.e)
    zs = [complex(-1 - 1e-8, 0), complex(-1 + 1e-8, 0), complex(-1, 0)]
    upper, dropped = R._resolve_clusters(ch, zs)
    # no circle counts 3: the fallback circle of radius 1e-3 (1 + |c|) counts 2 (centroid to ~eps / r^2)
    assert dropped == 1 and len(upper) == 2
    assert all(abs(z + 1) < 1e-10 and z.imag == 0.0 for z in upper)


def _close_real_pair(d):
    b = -(1 - d) / np.e
    lo = brentq(lambda s: f_scalar(s, 0.0, b), -1.1, -1.0, xtol=1e-16)
    hi = brentq(lambda s: f_scalar(s, 0.0, b), -1.0, -0.9, xtol=1e-16)
    return b, lo, hi


@pytest.mark.parametrize("d", [1.25e-11, 1.25e-9, 1e-10])
def test_close_distinct_simple_roots_stay(d):
    """Two real roots 2 sqrt(2 d) apart (1e-5 .. 1e-4): both are kept as they are."""
    b, lo, hi = _close_real_pair(d)
    zs = [complex(R._newton(char(0.0, b), hi + 1e-7)[0]), complex(R._newton(char(0.0, b), lo - 1e-7)[0])]
    assert abs(zs[0] - hi) < 1e-9 and abs(zs[1] - lo) < 1e-9
    upper, dropped = R._resolve_clusters(char(0.0, b), zs)
    assert dropped == 0 and upper == zs


def test_roots_closer_than_1e_7_are_merged_into_a_double_root():
    """Two real roots 2 sqrt(2 d) = 2e-8 apart: below the 1e-7 (1 + |c|) separation they are one
    double root at their mean."""
    b, lo, hi = _close_real_pair(5e-17)
    upper, dropped = R._resolve_clusters(char(0.0, b), [complex(hi), complex(lo)])
    assert dropped == 0 and len(upper) == 2
    assert all(abs(z - (lo + hi) / 2) < 1e-10 for z in upper)


def test_a_close_complex_pair_keeps_one_upper_root():
    """b = -(1 + 1e-6)/e: roots -1 + ... +- 0.0014 j.  Two candidates on the upper one: the
    contours stay below 0.4 |c - conj(c)| and count one root; one is dropped."""
    b = -(1 + 1e-6) / np.e
    r = lw(0.0, b, 1.0, 0)
    upper, dropped = R._resolve_clusters(char(0.0, b), [r, r + 1e-9])
    assert dropped == 1 and len(upper) == 1
    assert abs(upper[0] - r) < 1e-10 and upper[0].imag > 1e-3
    assert abs(f_scalar(upper[0], 0.0, b)) < 1e-14


def test_a_cluster_next_to_another_root_uses_a_circle_that_excludes_it():
    """Double root at -1 and a simple root 0.05 away: the circle is at most 0.4 of the distance."""
    A0 = np.diag([0.0, -1.05])
    A1 = np.diag([-1.0 / np.e, 0.0])
    ch = R._Char(A0, A1, 1.0, False)
    zs = [complex(-1 - 1e-8), complex(-1 + 1e-8), complex(-1.05)]
    upper, dropped = R._resolve_clusters(ch, zs)
    assert dropped == 0 and len(upper) == 3
    assert abs(upper[0] + 1) < 1e-12 and abs(upper[1] + 1) < 1e-12 and upper[2] == -1.05


def test_a_defective_triple_root_of_a_jordan_chain():
    """A0 = -I + N (N nilpotent, 3 x 3), A1 = -0.5 I: det Delta = f(s)^3, f(s) = s + 1 + 0.5 e^{-s}.
    Newton stalls at eps^(1/3) around the root; the centroid is exact to ~1e-12."""
    A0 = -np.eye(3) + np.diag([1.0, 1.0], 1)
    A1 = -0.5 * np.eye(3)
    ch = R._Char(A0, A1, 1.0, False)
    r = lw(-1.0, -0.5, 1.0, 0)
    zs = [r + 3e-6, r + 3e-6 * np.exp(2j), r + 2e-6 * np.exp(-1j)]
    zs = [complex(z.real, abs(z.imag)) for z in zs]
    upper, dropped = R._resolve_clusters(ch, zs)
    assert dropped == 0 and len(upper) == 3
    assert all(abs(z - r) < 1e-11 for z in upper)


def test_cluster_that_no_contour_confirms_keeps_its_members(monkeypatch):
    """When the contour is unreliable at every radius the members are kept as given."""
    monkeypatch.setattr(R, "_contour_moments", lambda ch, c, r, K=64: (math.nan, complex(math.nan), math.inf))
    zs = [ROOTS[0], ROOTS[0] + 1e-9]
    upper, dropped = R._resolve_clusters(char(A, B), zs)
    assert upper == zs and dropped == 0


def test_cluster_fallback_radius_when_the_error_estimate_is_too_large(monkeypatch):
    """With the error test failing at every radius, the fallback radius max(10 spread, 1e-3 (1 + |c|))
    is used without it."""
    real = R._contour_moments
    seen = []

    def fake(ch, c, r, K=64):
        m, cen, err = real(ch, c, r, K)
        seen.append(r)
        return m, cen, 1.0

    monkeypatch.setattr(R, "_contour_moments", fake)
    ch = char(0.0, -1.0 / np.e)
    upper, dropped = R._resolve_clusters(ch, [complex(-1 - 1e-8), complex(-1 + 1e-8)])
    c = -1.0
    assert seen[:3] == pytest.approx([0.1 * (1 + abs(c)), 0.03 * (1 + abs(c)), 0.01 * (1 + abs(c))])
    assert seen[3] == pytest.approx(1e-3 * (1 + abs(c)))
    assert len(upper) == 2 and all(abs(z + 1) < 1e-10 for z in upper) and dropped == 0


def test_cluster_radius_sequence_and_rmax(monkeypatch):
    real = R._contour_moments
    seen = []

    def spy(ch, c, r, K=64):
        seen.append(r)
        return real(ch, c, r, K)

    monkeypatch.setattr(R, "_contour_moments", spy)
    # the double root at -1 and a simple root 0.05 away: rmax = 0.4 * 0.05 = 0.02 caps 0.2 and 0.06
    A0 = np.diag([0.0, -1.05])
    A1 = np.diag([-1.0 / np.e, 0.0])
    ch = R._Char(A0, A1, 1.0, False)
    R._resolve_clusters(ch, [complex(-1 - 1e-8), complex(-1 + 1e-8), complex(-1.05)])
    assert seen[0] == pytest.approx(0.02)


# ----------------------------------------------------------------------------- _refine
def test_refine_appends_conjugates_of_complex_roots_only():
    a, b = -1.0, 0.2
    r = brentq(lambda s: f_scalar(s, a, b), -2.0, 0.0, xtol=1e-15)
    A0 = np.diag([A, a])
    A1 = np.diag([B, b])
    ch = R._Char(A0, A1, 1.0, False)
    out, dropped = R._refine(ch, np.array([ROOTS[0], ROOTS[0].conjugate(), r + 1e-3]), 3)
    assert dropped == 0 and len(out) == 3
    assert abs(out[0] - ROOTS[0]) < 1e-13 and out[1] == out[0].conjugate()
    assert out[2].imag == 0.0 and abs(out[2] - r) < 1e-14


# ----------------------------------------------------------------------------- _group_idx, _match_err
def test_group_idx_single_linkage_in_order_of_first_member():
    zs = [0.0, 5.0, 1e-4, 5.0 + 1.5e-4 * 6, 2e-4 * 1.0, 9.0]
    # tol 1e-4 (1 + |z|): 0 ~ 1e-4 (1e-4 <= 1e-4), 1e-4 ~ 2e-4 (chain), 5 ~ 5.0009 (<= 6e-4? no)
    g = R._group_idx(zs, 1e-4)
    assert g == [[0, 2, 4], [1], [3], [5]]
    g = R._group_idx([5.0, 5.0 + 5.9e-4, 0.0, 1.0], 1e-4)
    assert g == [[0, 1], [2], [3]]
    assert R._group_idx([1.0, 1.0 + 2.1e-4], 1e-4) == [[0], [1]]
    assert R._group_idx([1j, 1j + 1.9e-4j], 1e-4) == [[0, 1]]


def test_match_err_is_the_worst_relative_error_of_the_best_assignment():
    a = np.array([1.0 + 1j, -2.0, 3.0j])
    b = np.array([3.0j + 1e-3, 1.0 + 1j + 2e-3, -2.0 - 4e-3])
    expect = max(1e-3 / (1 + 3.0), 2e-3 / (1 + abs(1 + 1j)), 4e-3 / 3.0)
    assert R._match_err(a, b) == pytest.approx(expect, rel=1e-12)
    assert R._match_err(a, b[:2]) == math.inf
    assert R._match_err(np.zeros(0, complex), np.zeros(0, complex)) == 0.0
