"""``uavgames analyze`` for kind ``containment``: graph facts, gains and the certificates, as one dict.

Keys (strict JSON; unbounded values are ``null``): ``assumption9``, ``pinned_laplacian_eigs``
(eigenvalues of ``H = sum_j psi_j`` from the definition), ``lambdas`` (each follower's
``lambda_i = h_ii``), ``c``, ``K`` / ``N`` (per follower, (5.48)-(5.49)), ``global_max_real_eig``
and ``global_l2_gain`` (all followers together, the stabilizing sign ``u_i = + c_i K_i xi_i``,
from ``w`` to ``xi``; ``global_l2_gain_cost``: to the outputs the local games weigh),
``theorem10_psd``, ``sufficient_condition`` ((5.50) with ``c_i lambda_i >= 1``), and the details:
``remarks_17_18``, ``seed_sign`` (the loop with (5.13)'s ``u_i = - c_i K_i xi_i``),
``worst_case`` (the loop with ``w_i = -N_i xi_i`` on the well-informed followers, section 5.4),
``worst_case_game`` (with the local game's ``w_i = gamma^-2 D'P_i delta_i``, (5.21)), ``local``
(Theorem 11 per follower), ``theorem10_gap``, ``condition_547``, ``hover_thrust_N``.
"""

from __future__ import annotations

import numpy as np

from uavgames.containment.certificate import global_loop, local_checks, theorem10_gap
from uavgames.containment.game import ContainmentDesign
from uavgames.containment.hull import containment_target
from uavgames.errors import ScenarioError

__all__ = ["analyze_containment", "design_summary"]


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def design_summary(d: ContainmentDesign) -> dict:
    """Everything about a design that does not depend on positions."""
    g = d.graph
    eig = np.linalg.eigvals(g.pinned_laplacian)
    eig = eig[np.lexsort((eig.imag, -eig.real))]
    plus = global_loop(d, sign=+1)
    minus = global_loop(d, sign=-1)
    wc = global_loop(d, worst_case=True)
    wc_game = global_loop(d, worst_case=True, form="game")
    return {
        "assumption9": bool(g.assumption9),
        "well_informed": [i + 1 for i in g.well_informed],
        "uninformed": [i + 1 for i in g.uninformed],
        "pinned_laplacian_eigs": [float(e.real) for e in eig] if np.all(np.abs(eig.imag) < 1e-9)
        else [[float(e.real), float(e.imag)] for e in eig],
        "lambdas": d.lambdas.tolist(),
        "c": d.c.tolist(),
        "c_lambda": (d.c * d.lambdas).tolist(),
        "gamma": d.gamma,
        "K": [f.K.tolist() for f in d.followers],
        "N": [f.N.tolist() for f in d.followers],
        "global_max_real_eig": plus.max_real_eig,
        "global_l2_gain": _finite(plus.l2_gain),
        "global_l2_gain_check": _finite(plus.l2_gain_check),  # null when not run (large groups)
        "global_l2_gain_cost": _finite(plus.l2_gain_cost),
        "theorem10_psd": d.theorem10_psd,
        "theorem10_min_eig": [f.theorem10_min_eig for f in d.followers],
        "theorem10_gap": theorem10_gap(d),
        "sufficient_condition": d.condition_550,
        "condition_547": d.condition_547,
        "seed_sign": {"law": "u_i = -c_i K_i xi_i (5.13)", "max_real_eig": minus.max_real_eig,
                      "hurwitz": minus.hurwitz},
        "worst_case": {"law": "w_i = -N_i xi_i on the well-informed followers", "max_real_eig": wc.max_real_eig,
                       "hurwitz": wc.hurwitz, "l2_gain": _finite(wc.l2_gain)},
        "worst_case_game": {"law": "w_i = gamma^-2 D'P_i delta_i (5.21) on the well-informed followers",
                            "max_real_eig": wc_game.max_real_eig, "hurwitz": wc_game.hurwitz,
                            "l2_gain": _finite(wc_game.l2_gain)},
        "local": [c.to_dict() for c in local_checks(d)],
        "remarks_17_18": g.remark_facts(),
        "gare_residual_max": max(f.residual for f in d.followers),
    }


def analyze_containment(scn) -> dict:
    """The analysis of a containment scenario (see the module doc)."""
    from uavgames.containment.schema import ContainmentScenario

    if not isinstance(scn, ContainmentScenario):
        raise ScenarioError(f"scenario '{scn.name}' is of kind '{scn.kind}', not containment")
    b = scn.to_domain()
    out = {"scenario": scn.name, **design_summary(b.design)}
    out["containment_target_m"] = containment_target(b.design.graph, b.leaders).tolist()
    out["hover_thrust_N"] = b.params.weight
    return out
