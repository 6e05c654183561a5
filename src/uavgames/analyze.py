"""``uavgames analyze``: stability certificates of a formation scenario.

Builds the matrices from the scenario (graph, gains, delay, beta) and calls
:mod:`uavgames.analysis.delay` -- Theorem 2 (Hurwitz), Theorem 3's frequency
test (sup rho, largest certified beta), the exact rightmost characteristic
roots and the delay margin, and Theorem 4's LMI.  Nothing here reads a
number from the seed.

Models:

* ``seed`` -- the seed's retarded form (2.48) ``x' = J x + beta J x(t - tau)``
  (or its distributed form (2.52) when ``seed_form.form: distributed``),
  with ``tau`` and ``beta`` from ``seed_form``;
* ``physical`` -- each follower's own state undelayed, every received
  neighbour / leader state delayed by ``links.delay.tau``
  (:func:`~uavgames.analysis.delay.physical_delay_matrices`).
"""

from __future__ import annotations

import math

import numpy as np

from uavgames.analysis import delay as D
from uavgames.errors import ScenarioError
from uavgames.io.scenario import FormationScenario


def analyze_formation(scn: FormationScenario, model: str | None = None) -> dict:
    """Certificates of a formation scenario as a JSON-ready dict (keys in the module doc of the CLI)."""
    if not isinstance(scn, FormationScenario):
        raise ScenarioError(f"scenario '{scn.name}' is of kind '{scn.kind}'; `analyze` needs a formation scenario")
    model = model or ("seed" if scn.seed_form.enabled else "physical")
    if model not in ("seed", "physical"):
        raise ScenarioError(f"model must be 'seed' or 'physical', got {model!r}")
    from uavgames.pipeline import build_formation

    b = build_formation(scn)
    graph, gains = b.formation.graph, b.gains
    th2 = D.theorem2(graph, gains)
    J = D.formation_matrix(graph, gains)
    distributed = model == "seed" and scn.seed_form.form == "distributed"
    if model == "seed":
        beta, tau = float(scn.seed_form.beta), float(scn.seed_form.tau)
        A0, A1 = D.seed_delay_matrices(graph, gains, beta)
        label = "seed-distributed (2.52)" if distributed else "seed-retarded (2.48)"
    else:
        if scn.links.delay.kind != "constant":
            raise ScenarioError("the physical-model analysis needs links.delay.kind: constant (one tau for all "
                                "links); per-link and time-varying delays are simulated, not analysed")
        beta, tau = 1.0, float(scn.links.delay.tau)
        A0, A1 = D.physical_delay_matrices(graph, gains)
        label = "physical links (own state undelayed)"
    if model == "seed":  # Theorem 3's test on the seed's form: rho((jwI - J)^-1 beta J)
        rho = D.sup_rho(J, beta=beta)
        bmax = D.beta_max_delay_independent(J)
    else:  # the same frequency test on the link model: rho((jwI - A0)^-1 A1)
        rho = D.sup_rho(A0, 1.0, A1=A1)
        bmax = D.beta_max_delay_independent(A0, A1=A1)
    roots = D.rightmost_roots(A0, A1, tau, distributed=distributed, count=6)
    margin = D.delay_margin(A0, A1, distributed=distributed)
    lmi = D.lmi_seed(J, beta=beta)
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
        corr = D.lmi_corrected(A0, A1, tau)
        out["lmi_corrected"] = {"feasible": bool(corr.feasible), "status": corr.status, "form": corr.form}
    return out
