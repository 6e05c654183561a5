"""Issue 8, item 5: stability verdicts respect round-off - a root on the imaginary axis is marginal.

``x' = J x - J x(t - tau)`` (the seed form (2.48) with ``beta = -1``) has
``Delta(0) = -J + J = 0``: ``s = 0`` is a root for every delay, so it is never
asymptotically stable.  Before the fix ``uavgames analyze`` printed
``"stable_at_tau": true`` for it (the zero root came out as ``-1.2e-17``).

Every expectation is computed independently of :mod:`uavgames.delay`: closed
forms for scalar equations, Lambert-W roots of ``s = a + b e^{-s tau}`` per
eigenvalue of ``J^c`` (``A1 = beta J`` commutes with ``J``, so ``det Delta``
factors; the eigenvalues from ``s^2 + mu kd s + mu kp``, exact even where
``J^c`` is defective), Newton from many starts for the distributed form.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from typer.testing import CliRunner

from delay_oracles import SEED_GRAPHS, commuting_margin, jc_eigenvalues, lambert_roots, newton_multistart
from uavgames.cli import app
from uavgames.control.backstepping import BacksteppingGains
from uavgames.core.jsonio import loads_strict
from uavgames.delay import (
    AXIS_RTOL,
    DelayMarginResult,
    Stability,
    axis_tolerance,
    beta_max_delay_independent,
    delay_margin,
    stability_at,
    sup_rho,
)
from uavgames.errors import AnalysisError, UavgamesError
from uavgames.formation import analysis
from uavgames.formation.analysis import check_consistent
from uavgames.formation.matrices import formation_matrix
from uavgames.graphs import Digraph

runner = CliRunner()
GAINS = BacksteppingGains()
#: scenario whose graph is the seed graph, and the overrides that turn on the seed form with tau = 2 s
SCENARIOS = {
    "2.58": "formation-undirected",
    "2.59": "formation-directed-delay",
    "2.60": "formation-2uav-circle",
}
SEED_ON = ["--set", "seed_form.enabled=true", "--set", "seed_form.form=retarded", "--set", "seed_form.tau=2"]


def analyze(scenario, *overrides):
    res = runner.invoke(app, ["analyze", scenario, *SEED_ON, *overrides, "--json"])
    assert res.exit_code == 0, res.stdout
    return loads_strict(res.stdout)


def jc_eigs(name):
    """Eigenvalues of J^c of a seed graph from the closed form (exact also for the defective chains)."""
    d = Digraph(*SEED_GRAPHS[name])
    lg = np.linalg.eigvalsh(d.lg) if name == "2.58" else np.diag(d.lg)  # chains: L + G triangular
    return jc_eigenvalues(lg, GAINS)


def lambert_all(eigs, beta, tau):
    """Roots of det(sI - J - beta J e^{-s tau}): s = mu + beta mu e^{-s tau} per eigenvalue mu."""
    return np.concatenate([lambert_roots(mu, beta * mu, tau) for mu in eigs])


def assert_consistent(out):
    """The keys of one analyze output do not contradict each other."""
    verdict = out["stability_at_tau"]
    assert verdict in ("stable", "marginal", "unstable")
    assert out["stable_at_tau"] is (verdict == "stable")
    margin = out["delay_margin_s"]
    if out["delay_independent"]:
        assert margin is None and verdict == "stable"
    if margin is not None and out["tau_s"] < margin * (1 - 1e-6) and margin > 0:
        assert verdict == "stable"
    if out["zero_root_for_every_tau"]:
        assert margin == 0.0 and verdict != "stable" and not out["delay_independent"]
    alpha = max(r[0] for r in out["rightmost_roots"])
    tol = out["axis_tolerance"]
    assert (verdict == "unstable") == (alpha > tol)


# ----------------------------------------------------------------------------- scalar closed forms
@pytest.mark.parametrize("tau", [0.0, 0.3, 2.0, 10.0])
def test_scalar_a_equals_minus_b_has_a_zero_root_for_every_delay(tau):
    """x' = -x + x(t - tau): Delta(0) = 0 for every tau; Lambert: s = -1 + W_k(tau e^tau) / tau, and
    W_0(tau e^tau) = tau gives s = 0, every other branch Re s < 0 (|b| = |a|: no root with Re s > 0)."""
    st = stability_at([[-1.0]], [[1.0]], tau, count=4)
    assert st.verdict is Stability.MARGINAL and not st.stable
    assert st.zero_is_root
    assert np.min(np.abs(st.on_axis)) <= st.tol
    if tau > 0:
        ref = lambert_roots(-1.0, 1.0, tau)
        assert abs(ref[0]) < 1e-12 and ref[1].real < -1e-3
        assert st.rightmost[1].real == pytest.approx(ref[1].real, rel=1e-8)
    m = delay_margin([[-1.0]], [[1.0]])
    assert m.tau == 0.0 and not m.delay_independent and not m.stable_at_zero
    assert m.zero_root_for_every_tau and m.method == "marginal-at-zero"
    s = sup_rho([[-1.0]], 1.0, A1=[[1.0]])
    assert not s.delay_independent and not s.sum_hurwitz and s.sum_marginal


@pytest.mark.parametrize("gap, verdict", [(1e-6, Stability.STABLE), (1e-12, Stability.MARGINAL)])
def test_scalar_a_plus_b_slightly_negative(gap, verdict):
    """x' = -x + (1 - gap) x(t - tau): |b| < |a|, stable for every delay, with the real root
    s ~ -gap / (1 + tau) (Lambert, principal branch).  gap = 1e-6 is far outside the axis tolerance
    (2e-9 here): stable, delay-independent, certified.  gap = 1e-12 is inside it: marginal by the
    stated tolerance, so neither a margin nor a certificate may claim "every delay"."""
    a, b, tau = -1.0, 1.0 - gap, 2.0
    ref = lambert_roots(a, b, tau)
    assert ref[0].imag == 0.0 or abs(ref[0].imag) < 1e-15
    assert ref[0].real == pytest.approx(-gap / (1 + b * tau), rel=1e-3, abs=1e-15)
    tol = axis_tolerance([[a]], [[b]], tau)
    assert tol == pytest.approx(AXIS_RTOL * (abs(a) + abs(b)))
    st = stability_at([[a]], [[b]], tau, count=3)
    assert st.verdict is verdict
    assert st.rightmost[0].real == pytest.approx(ref[0].real, rel=1e-3, abs=1e-15)
    m = delay_margin([[a]], [[b]])
    s = sup_rho([[a]], 1.0, A1=[[b]])
    if verdict is Stability.STABLE:
        assert m.delay_independent and math.isinf(m.tau) and s.delay_independent
    else:
        assert m.tau == 0.0 and not m.delay_independent and m.method == "marginal-at-zero"
        assert not s.delay_independent and s.sum_marginal
    check_consistent(st, m, s)  # whatever the verdict, the three agree


def test_pure_imaginary_pair_at_the_closed_form_margin():
    """x' = -x - 2 x(t - tau): w = sqrt(b^2 - a^2) = sqrt(3), tau* = arccos(-a/b) / w = (pi/3)/sqrt(3);
    at tau* the pair +-j sqrt(3) is on the axis: marginal, just below stable, just above unstable."""
    a, b = -1.0, -2.0
    w = math.sqrt(3.0)
    tau = math.acos(-a / b) / w
    ref = lambert_roots(a, b, tau)
    assert abs(ref[0].real) < 1e-12 and abs(ref[0].imag) == pytest.approx(w, rel=1e-12)
    st = stability_at([[a]], [[b]], tau, count=4)
    assert st.verdict is Stability.MARGINAL and not st.zero_is_root
    assert len(st.on_axis) == 2 and np.allclose(np.abs(st.on_axis.imag), w, rtol=1e-10)
    m = delay_margin([[a]], [[b]])
    assert m.tau == pytest.approx(tau, rel=1e-10) and m.stable_at_zero and not m.delay_independent
    assert stability_at([[a]], [[b]], m.tau).verdict is Stability.MARGINAL  # the computed margin, too
    for f, want in [(0.999, Stability.STABLE), (1.0, Stability.MARGINAL), (1.001, Stability.UNSTABLE)]:
        s = stability_at([[a]], [[b]], f * tau)
        assert s.verdict is want, (f, s.message)
        check_consistent(s, m, sup_rho([[a]], 1.0, A1=[[b]]))


def test_distributed_det_a0_plus_tau_a1_zero():
    """x' = -x + 0.5 int_{-tau}^0 x: Delta(0) = 1 - 0.5 tau, so s = 0 is a root exactly at tau = 2 (and
    the real root is positive beyond: Delta(0) < 0 and Delta(s) -> +inf on the real axis)."""
    A0, A1 = [[-1.0]], [[0.5]]
    st = stability_at(A0, A1, 2.0, distributed=True, count=3)
    assert st.verdict is Stability.MARGINAL and st.zero_is_root and not st.stable
    assert st.tol == pytest.approx(AXIS_RTOL * (1.0 + 2.0 * 0.5))
    m = delay_margin(A0, A1, distributed=True)
    assert m.tau == pytest.approx(2.0, rel=1e-12) and m.omega == 0.0 and not m.zero_root_for_every_tau
    assert stability_at(A0, A1, 1.9, distributed=True).verdict is Stability.STABLE
    up = stability_at(A0, A1, 2.1, distributed=True)
    assert up.verdict is Stability.UNSTABLE
    # the positive real root at tau = 2.1: s + 1 = 0.5 (1 - e^{-2.1 s}) / s, by bisection on the real line
    g = lambda s: s + 1.0 - 0.5 * (-math.expm1(-2.1 * s)) / s
    lo, hi = 1e-9, 1.0
    assert g(lo) < 0 < g(hi)
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if g(mid) < 0 else (lo, mid)
    assert up.rightmost[0].real == pytest.approx(lo, rel=1e-9)
    for tau in (1.9, 2.0, 2.1):
        check_consistent(stability_at(A0, A1, tau, distributed=True), m)


def test_seed_matrices_with_beta_minus_one_are_never_certified():
    """A0 + A1 = J - J = 0: neither Theorem 3's test, nor the margin, nor beta_max may claim -1."""
    J = formation_matrix(Digraph(*SEED_GRAPHS["2.59"]), GAINS)
    s = sup_rho(J, -1.0)
    assert not s.delay_independent and s.sum_marginal and not s.sum_hurwitz
    m = delay_margin(J, -J)
    assert m.tau == 0.0 and m.zero_root_for_every_tau and not m.delay_independent
    # real eigenvalues (K1 = 1, K2 = 5): the seed's interval (-1, 1] is right, and its open end is marginal:
    # beta = 1 is stable at every delay, beta = -1 (s = 0 for every delay) at none
    Jr = formation_matrix(Digraph(*SEED_GRAPHS["2.60"]), BacksteppingGains(K1=(1.0, 1.0, 1.0), K2=(5.0, 5.0, 5.0)))
    b = beta_max_delay_independent(Jr)
    assert b.beta_max == pytest.approx(1.0, rel=1e-9) and not b.minus_boundary_certified
    for tau in (0.5, 5.0):
        assert stability_at(Jr, Jr, tau).verdict is Stability.STABLE
        assert stability_at(Jr, -Jr, tau).verdict is Stability.MARGINAL


# ----------------------------------------------------------------------------- the CLI on the seed's graphs
@pytest.mark.parametrize("name", ["2.59", "2.60"])
def test_cli_beta_minus_one_on_the_chains_is_marginal(name):
    """Seed form with beta = -1, tau = 2 s on the directed chains: s = 0 (Delta(0) = 0) and every other
    root in the left half plane (Lambert roots per eigenvalue): marginal, not stable."""
    out = analyze(SCENARIOS[name], "--set", "seed_form.beta=-1")
    eigs = jc_eigs(name)
    assert out["max_real_eig"] == pytest.approx(np.max(eigs.real), abs=1e-4)  # the seed's gains and graph
    ref = lambert_all(eigs, -1.0, 2.0)
    assert np.min(np.abs(ref)) < 1e-12  # s = 0
    assert np.max(ref[np.abs(ref) > 1e-9].real) < -1e-2  # the rest are stable
    assert out["stability_at_tau"] == "marginal" and out["stable_at_tau"] is False
    assert out["delay_margin_s"] == 0.0 and out["delay_independent"] is False
    assert out["theorem3_certifies"] is False and out["zero_root_for_every_tau"] is True
    assert max(abs(r[0]) for r in out["rightmost_roots"]) <= out["axis_tolerance"]
    assert_consistent(out)


@pytest.mark.parametrize("tau, verdict", [(1.0, "marginal"), (2.0, "unstable")])
def test_cli_beta_minus_one_on_the_undirected_path(tau, verdict):
    """(2.58) has a lower damping ratio: with beta = -1 the zero root is joined by a pair that crosses
    into the right half plane between 1 s and 2 s (Lambert: 0.1166 +- 2.1344j at 2 s)."""
    out = analyze(SCENARIOS["2.58"], "--set", "seed_form.beta=-1", "--set", f"seed_form.tau={tau}")
    ref = lambert_all(jc_eigs("2.58"), -1.0, tau)
    rest = ref[np.abs(ref) > 1e-9]
    top = rest[np.argmax(rest.real)]
    assert bool(top.real > 0) is (verdict == "unstable")
    assert out["stability_at_tau"] == verdict and out["stable_at_tau"] is False
    r0 = out["rightmost_roots"][0]
    if verdict == "unstable":
        assert r0[0] == pytest.approx(top.real, rel=1e-8) and abs(r0[1]) == pytest.approx(abs(top.imag), rel=1e-9)
    else:
        assert abs(r0[0]) <= out["axis_tolerance"]
    assert out["delay_margin_s"] == 0.0 and out["zero_root_for_every_tau"] is True
    assert_consistent(out)


def test_cli_at_the_closed_form_margin_of_the_directed_chain():
    """beta = 1 on (2.59): a (defective, triple) pair +-j w reaches the axis at the closed-form margin
    (w = 2 Im mu, tau = (-arg((jw - mu)/mu) mod 2 pi) / w): marginal there, stable 1 % below, unstable above."""
    tau = float(commuting_margin(jc_eigs("2.59")))
    out = analyze(SCENARIOS["2.59"], "--set", "seed_form.beta=1", "--set", f"seed_form.tau={tau!r}")
    assert out["stability_at_tau"] == "marginal" and out["stable_at_tau"] is False
    assert out["delay_margin_s"] == pytest.approx(tau, rel=1e-9)
    assert abs(out["rightmost_roots"][0][1]) == pytest.approx(math.sqrt(3.75), rel=1e-9)
    assert_consistent(out)
    J = formation_matrix(Digraph(*SEED_GRAPHS["2.59"]), GAINS)
    assert stability_at(J, J, 0.99 * tau).verdict is Stability.STABLE
    assert stability_at(J, J, 1.01 * tau).verdict is Stability.UNSTABLE


def test_cli_distributed_form_at_det_zero():
    """(2.52) with beta = -0.5 and tau = 2 s: Delta(0) = -J (1 + beta tau) = 0, so s = 0 is a root; the
    other roots (Newton from a grid of starts on s^2 - mu s - beta mu (1 - e^{-2 s}), per eigenvalue,
    which adds one spurious zero) are in the left half plane: marginal, and 2 s is the delay margin."""
    out = analyze(SCENARIOS["2.59"], "--set", "seed_form.form=distributed", "--set", "seed_form.beta=-0.5")
    beta, tau = -0.5, 2.0
    starts = [complex(x, y) for x in np.linspace(-2, 3, 11) for y in np.linspace(-12, 12, 25)]
    for mu in np.unique(np.round(jc_eigs("2.59"), 12)):
        f = lambda s, mu=mu: s * s - mu * s - beta * mu * (-np.expm1(-tau * s))
        df = lambda s, mu=mu: 2 * s - mu - beta * mu * tau * np.exp(-tau * s)
        roots = newton_multistart(f, df, starts)
        assert roots.size and np.max(roots[np.abs(roots) > 1e-6].real) < -1e-2
    assert out["stability_at_tau"] == "marginal" and out["stable_at_tau"] is False
    assert out["delay_margin_s"] == pytest.approx(2.0, rel=1e-12) and out["zero_root_for_every_tau"] is False
    assert_consistent(out)


# ----------------------------------------------------------------------------- contradictions are errors
def test_a_contradiction_is_an_error_not_an_answer():
    st = stability_at([[-1.0]], [[1.0]], 1.0)  # marginal
    fake = DelayMarginResult(math.inf, math.nan, True, True, (), None, None, "frequency-sweep", False, "fake")
    with pytest.raises(AnalysisError, match="stable for every delay"):
        check_consistent(st, fake)
    assert issubclass(AnalysisError, UavgamesError) and issubclass(AnalysisError, RuntimeError)
    below = DelayMarginResult(5.0, 1.0, True, False, (), True, True, "frequency-sweep", False, "fake")
    with pytest.raises(AnalysisError, match="below the delay margin"):
        check_consistent(st, below)


def test_cli_reports_a_contradiction_as_an_analysis_error(monkeypatch):
    """A (simulated) margin bug that says "delay independent" for beta = -1 is not printed as an answer."""
    def bad_margin(A0, A1, distributed=False):
        return DelayMarginResult(math.inf, math.nan, True, True, (), None, None, "frequency-sweep",
                                 bool(distributed), "fake")

    monkeypatch.setattr(analysis, "delay_margin", bad_margin)
    res = runner.invoke(app, ["analyze", SCENARIOS["2.59"], "--set", "seed_form.beta=-1", "--json"])
    assert res.exit_code == 2
    err = loads_strict(res.stdout)
    assert err["error"] == "AnalysisError" and "contradicting" in err["message"]
