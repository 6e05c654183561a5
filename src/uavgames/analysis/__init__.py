"""Stability analysis: delay stability of the formation error dynamics (seed section 2.3).

See :mod:`uavgames.analysis.delay`.
"""

from __future__ import annotations

from uavgames.analysis.delay import (
    BetaMaxResult,
    DelayMarginResult,
    LmiResult,
    RootsResult,
    SupRhoResult,
    Theorem2Result,
    beta_max_delay_independent,
    characteristic_matrix,
    characteristic_roots,
    delay_margin,
    formation_matrix,
    lmi_corrected,
    lmi_corrected_tau_max,
    lmi_seed,
    physical_delay_matrices,
    rightmost_roots,
    seed_delay_matrices,
    sup_rho,
    theorem2,
)

__all__ = [
    "BetaMaxResult",
    "DelayMarginResult",
    "LmiResult",
    "RootsResult",
    "SupRhoResult",
    "Theorem2Result",
    "beta_max_delay_independent",
    "characteristic_matrix",
    "characteristic_roots",
    "delay_margin",
    "formation_matrix",
    "lmi_corrected",
    "lmi_corrected_tau_max",
    "lmi_seed",
    "physical_delay_matrices",
    "rightmost_roots",
    "seed_delay_matrices",
    "sup_rho",
    "theorem2",
]
