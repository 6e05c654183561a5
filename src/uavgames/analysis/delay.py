"""Deprecated: the old home of the delay analysis; import from the new places.

This module only re-exports, for one release; it will be removed.  Where each
name went:

* :mod:`uavgames.delay` (the generic delay toolkit):
  ``sup_rho``, ``SupRhoResult``, ``beta_max_delay_independent``,
  ``BetaMaxResult`` (:mod:`uavgames.delay.frequency`);
  ``characteristic_matrix``, ``characteristic_roots``, ``rightmost_roots``,
  ``RootsResult``, ``MAX_COLLOCATION_SIZE`` (:mod:`uavgames.delay.roots`);
  ``delay_margin``, ``DelayMarginResult``, ``MARGINAL_MODULUS``
  (:mod:`uavgames.delay.margin`);
  ``lmi_seed``, ``lmi_corrected``, ``lmi_corrected_tau_max``, ``LmiResult``
  (:mod:`uavgames.delay.lmi`).  The private ``_as_tau`` is now the public
  :func:`uavgames.delay.validate_tau`.
* :mod:`uavgames.formation.matrices` (the seed's formation model):
  ``formation_matrix``, ``seed_delay_matrices``, ``physical_delay_matrices``,
  ``theorem2``, ``Theorem2Result``.

The constants are re-exported for reading only; to change one, set it on
the module that defines it (e.g. ``uavgames.delay.roots.MAX_COLLOCATION_SIZE``).
"""

from __future__ import annotations

from uavgames.delay import (
    MARGINAL_MODULUS,
    MAX_COLLOCATION_SIZE,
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
    "formation_matrix",
    "seed_delay_matrices",
    "physical_delay_matrices",
    "theorem2",
    "Theorem2Result",
    "sup_rho",
    "SupRhoResult",
    "beta_max_delay_independent",
    "BetaMaxResult",
    "characteristic_roots",
    "rightmost_roots",
    "RootsResult",
    "delay_margin",
    "DelayMarginResult",
    "lmi_seed",
    "lmi_corrected",
    "lmi_corrected_tau_max",
    "LmiResult",
    "characteristic_matrix",
]
