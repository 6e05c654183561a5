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
"""

from __future__ import annotations

import math

import numpy as np

from uavgames.delay import beta_max_delay_independent, delay_margin, lmi_corrected, lmi_seed, rightmost_roots, sup_rho
from uavgames.errors import ScenarioError
from uavgames.formation.matrices import formation_matrix, physical_delay_matrices, seed_delay_matrices, theorem2
from uavgames.formation.schema import FormationScenario

__all__ = ["analyze_formation", "MODELS"]

MODELS = ("seed", "physical")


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
    roots = rightmost_roots(A0, A1, tau, distributed=distributed, count=6)
    margin = delay_margin(A0, A1, distributed=distributed)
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
        "stable_at_tau": bool(np.max(np.real(roots)) < 0) if roots.size else None,
        "rightmost_roots": [[float(z.real), float(z.imag)] for z in roots],
        # Theorem 4's LMI (2.57) is stated for J^c whatever the delay model
        "lmi": {"feasible": bool(lmi.feasible), "status": lmi.status, "form": f"{lmi.form} on J^c"},
        "theorem3_certifies": bool(rho.delay_independent),
    }
    if distributed:
        corr = lmi_corrected(A0, A1, tau)
        out["lmi_corrected"] = {"feasible": bool(corr.feasible), "status": corr.status, "form": corr.form}
    return out
