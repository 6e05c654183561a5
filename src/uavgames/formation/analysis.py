"""``uavgames formation analyze``: delay-stability certificates of a formation scenario.

Builds the matrices from the scenario (graph, gains, delay, beta) and calls
the generic :mod:`uavgames.delay` toolkit -- Theorem 2 (Hurwitz), Theorem 3's
frequency test (sup rho, largest certified beta), the exact rightmost
characteristic roots and the delay margin, and Theorem 4's LMI.  Nothing here
reads a number from the seed.

Models:

* ``seed`` -- the seed's retarded form (2.48) ``x' = J x + beta J x(t - tau)``
  (or its distributed form (2.52) when ``seed_form.form: distributed``),
  with ``tau`` and ``beta`` from ``seed_form``;
* ``physical`` -- each follower's own state undelayed, every received
  neighbour / leader state delayed by ``links.delay.tau``
  (:func:`~uavgames.formation.matrices.physical_delay_matrices`).

Keys of the returned mapping whose value can be unbounded are ``inf`` in
Python and ``null`` in JSON: ``beta_max_delay_independent`` (``null``: every
beta is certified) and ``delay_margin_s`` (``null``: stable for every delay).

The verdict at ``tau_s`` is ``stability_at_tau``: ``"stable"``,
``"marginal"`` or ``"unstable"`` (:func:`uavgames.delay.stability_at`; a root
with ``|Re s| <= axis_tolerance`` is on the imaginary axis, so marginal);
``stable_at_tau`` is true only when it is ``"stable"``.  E.g. the seed form
with ``beta = -1`` is ``x' = J x - J x(t - tau)``: ``Delta(0) = 0``, so
``s = 0`` is a root for every delay - marginal (or unstable), margin 0,
never stable.  The verdicts are cross-checked (:func:`check_consistent`):
the delay margin, Theorem 3's certificate and the roots at ``tau_s`` must
agree, or :class:`~uavgames.errors.AnalysisError` is raised instead of a
contradicting answer.
"""

from __future__ import annotations

import math

from uavgames.delay import (
    DelayMarginResult,
    Stability,
    StabilityResult,
    SupRhoResult,
    beta_max_delay_independent,
    delay_margin,
    lmi_corrected,
    lmi_seed,
    stability_at,
    sup_rho,
)
from uavgames.errors import AnalysisError, ScenarioError
from uavgames.formation.matrices import formation_matrix, physical_delay_matrices, seed_delay_matrices, theorem2
from uavgames.formation.schema import FormationScenario

__all__ = ["analyze_formation", "check_consistent", "MODELS"]

MODELS = ("seed", "physical")

#: ``tau`` within this relative distance below the delay margin counts as "at the margin": there a
#: marginal verdict is no contradiction (the margin is polished to about 1e-13; 1e-6 leaves room).
MARGIN_RTOL = 1e-6


def _model_matrices(scn: FormationScenario, model: str, graph, gains):
    """``(A0, A1, beta, tau, label)`` of the chosen delay model."""
    if model == "seed":
        beta, tau = float(scn.seed_form.beta), float(scn.seed_form.tau)
        A0, A1 = seed_delay_matrices(graph, gains, beta)
        label = "seed-distributed (2.52)" if scn.seed_form.form == "distributed" else "seed-retarded (2.48)"
        return A0, A1, beta, tau, label
    if scn.links.delay.kind != "constant":
        raise ScenarioError("the physical-model analysis needs links.delay.kind: constant (one tau for all "
                            "links); per-link and time-varying delays are simulated, not analysed")
    A0, A1 = physical_delay_matrices(graph, gains)
    return A0, A1, 1.0, float(scn.links.delay.tau), "physical links (own state undelayed)"


def analyze_formation(scn: FormationScenario, model: str | None = None) -> dict:
    """Certificates of a formation scenario as a dict (see the module doc for unbounded values)."""
    if not isinstance(scn, FormationScenario):
        raise ScenarioError(f"scenario '{scn.name}' is of kind '{scn.kind}'; `analyze` needs a formation scenario")
    model = model or ("seed" if scn.seed_form.enabled else "physical")
    if model not in MODELS:
        raise ScenarioError(f"model must be 'seed' or 'physical', got {model!r}")
    b = scn.to_domain()
    graph, gains = b.formation.graph, b.gains
    th2 = theorem2(graph, gains)
    J = formation_matrix(graph, gains)
    distributed = model == "seed" and scn.seed_form.form == "distributed"
    A0, A1, beta, tau, label = _model_matrices(scn, model, graph, gains)
    if model == "seed":  # Theorem 3's test on the seed's form: rho((jwI - J)^-1 beta J)
        rho = sup_rho(J, beta=beta)
        bmax = beta_max_delay_independent(J)
    else:  # the same frequency test on the link model: rho((jwI - A0)^-1 A1)
        rho = sup_rho(A0, 1.0, A1=A1)
        bmax = beta_max_delay_independent(A0, A1=A1)
    st = stability_at(A0, A1, tau, distributed=distributed, count=6)
    roots = st.rightmost
    margin = delay_margin(A0, A1, distributed=distributed)
    # Theorem 3's test is about the retarded form: compare it only with a retarded margin
    check_consistent(st, margin, None if distributed else rho)
    lmi = lmi_seed(J, beta=beta)
    out = {
        "scenario": scn.name,
        "model": label,
        "hurwitz": bool(th2.hurwitz),
        "max_real_eig": float(th2.max_real_eig),
        "spanning_tree": bool(th2.spanning_tree),
        "sup_rho": float(rho.sup_rho),
        "beta": beta,
        "beta_max_delay_independent": float(bmax.beta_max),
        "delay_independent": bool(margin.delay_independent),
        "delay_margin_s": None if math.isinf(margin.tau) else float(margin.tau),
        "tau_s": tau,
        "stable_at_tau": st.verdict is Stability.STABLE,
        "stability_at_tau": st.verdict.value,
        "axis_tolerance": float(st.tol),
        "zero_root_for_every_tau": bool(margin.zero_root_for_every_tau),
        "rightmost_roots": [[float(z.real), float(z.imag)] for z in roots],
        # Theorem 4's LMI (2.57) is stated for J^c whatever the delay model
        "lmi": {"feasible": bool(lmi.feasible), "status": lmi.status, "form": f"{lmi.form} on J^c"},
        "theorem3_certifies": bool(rho.delay_independent),
    }
    if distributed:
        corr = lmi_corrected(A0, A1, tau)
        out["lmi_corrected"] = {"feasible": bool(corr.feasible), "status": corr.status, "form": corr.form}
    return out


def check_consistent(st: StabilityResult, margin: DelayMarginResult, rho: SupRhoResult | None = None) -> None:
    """Raise :class:`~uavgames.errors.AnalysisError` if the verdicts of one system contradict each other.

    ``st`` is the verdict at ``st.tau``, ``margin`` the delay margin of the same system (same
    ``distributed``), ``rho`` Theorem 3's frequency test of the same retarded system (or None).

    * delay-independent (margin infinite) => stable at every delay, in particular at ``tau``;
    * ``s = 0`` a root for every delay, or not stable at ``tau = 0`` => not stable at ``tau = 0``;
      a root at 0 for every delay => not stable at any ``tau``;
    * stable at 0 with a finite margin, ``tau < margin (1 - MARGIN_RTOL)`` => stable at ``tau``;
    * Theorem 3 certifies => the margin is infinite; with ``A0``, ``A0 + A1`` Hurwitz and no
      boundary case, not certified => the margin is finite (the test is necessary and sufficient).
    """
    if st.distributed != margin.distributed:
        raise AnalysisError("internal: the roots and the delay margin are of different delay models")
    tau, v = st.tau, st.verdict
    problems = []
    if margin.delay_independent and v is not Stability.STABLE:
        problems.append(f"the delay margin says stable for every delay, but the roots at tau = {tau:g} are "
                        f"{v.value} ({st.message})")
    if (margin.zero_root_for_every_tau or st.zero_is_root and not st.distributed) and v is Stability.STABLE:
        problems.append(f"s = 0 is a root for every delay, but the verdict at tau = {tau:g} is stable")
    if not margin.stable_at_zero and tau == 0.0 and v is Stability.STABLE:
        problems.append(f"the delay margin says not stable at tau = 0 ({margin.message}), the roots say stable")
    if margin.stable_at_zero and math.isfinite(margin.tau) and tau < margin.tau * (1.0 - MARGIN_RTOL) \
            and v is not Stability.STABLE:
        problems.append(f"tau = {tau:g} is below the delay margin {margin.tau:g}, but the roots are {v.value} "
                        f"({st.message})")
    if rho is not None:
        if rho.delay_independent and not margin.delay_independent:
            problems.append(f"Theorem 3's test certifies every delay ({rho.verdict}), but the delay margin is "
                            f"{margin.tau:g} s ({margin.message})")
        if (rho.a0_hurwitz and rho.sum_hurwitz and not rho.boundary and not rho.delay_independent
                and margin.delay_independent):
            problems.append(f"Theorem 3's test (necessary and sufficient here) finds rho = {rho.sup_rho:.6g} >= 1, "
                            f"but the delay margin is infinite ({margin.message})")
    if problems:
        raise AnalysisError("internal: contradicting stability verdicts: " + "; ".join(problems)
                            + ". Please report this with the scenario and overrides.")
