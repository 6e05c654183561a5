"""Deprecated: the old home of the delay analysis; import from the new places.

This package only re-exports, for one release; it will be removed.  The
generic delay toolkit (``sup_rho``, ``beta_max_delay_independent``,
``characteristic_matrix``, ``characteristic_roots``, ``rightmost_roots``,
``delay_margin``, ``lmi_seed``, ``lmi_corrected``, ``lmi_corrected_tau_max``
and their result classes) is :mod:`uavgames.delay`; the seed's formation
model (``formation_matrix``, ``seed_delay_matrices``,
``physical_delay_matrices``, ``theorem2``, ``Theorem2Result``) is
:mod:`uavgames.formation.matrices`.  See :mod:`uavgames.analysis.delay`.
"""

from __future__ import annotations

from uavgames.delay import (
    BetaMaxResult,
    DelayMarginResult,
    LmiResult,
    RootsResult,
    SupRhoResult,
    beta_max_delay_independent,
    characteristic_matrix,
    characteristic_roots,
    delay_margin,
    lmi_corrected,
    lmi_corrected_tau_max,
    lmi_seed,
    rightmost_roots,
    sup_rho,
)
from uavgames.formation.matrices import (
    Theorem2Result,
    formation_matrix,
    physical_delay_matrices,
    seed_delay_matrices,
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
