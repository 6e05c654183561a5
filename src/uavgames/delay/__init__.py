"""Linear time-delay systems: roots, frequency tests, delay margin, LMIs, simulation.

A generic toolkit: all functions are pure functions of matrices; nothing
reads files or keeps state, and nothing here knows about formations, graphs
or controllers (the seed's formation matrices are built by
:mod:`uavgames.formation.matrices`).

Models
------
* retarded (seed 2.48):    ``x'(t) = A0 x(t) + A1 x(t - tau)``,
  characteristic function ``Delta(s) = s I - A0 - A1 e^{-s tau}``;
* distributed (seed 2.52): ``x'(t) = A0 x(t) + A1 int_{-tau}^0 x(t + s) ds``
  (the integral is not divided by ``tau``),
  ``Delta(s) = s I - A0 - A1 (1 - e^{-s tau}) / s``.
  The quotient has a removable singularity at ``s = 0`` (value ``tau``), so
  ``Delta(0) = -A0 - tau A1`` and ``s = 0`` is a root only if
  ``det(A0 + tau A1) = 0``.

What is computed
----------------
* :func:`validate_tau` - the one check of a delay (finite, ``>= 0``, scalar).
* :mod:`~uavgames.delay.frequency`: :func:`sup_rho`,
  :func:`beta_max_delay_independent` - Theorem 3's frequency test.  With
  ``A0`` Hurwitz and ``A0 + A1`` Hurwitz, the retarded system is stable for
  every ``tau >= 0`` **if and only if** ``rho((j w I - A0)^-1 A1) < 1`` for
  all ``w > 0`` (Chen & Latchman 1995).
* :mod:`~uavgames.delay.roots`: :func:`characteristic_matrix`,
  :func:`rightmost_roots` / :func:`characteristic_roots` - exact roots by a
  Chebyshev collocation of the infinitesimal generator (Breda, Maset and
  Vermiglio, SIAM J. Sci. Comput. 27, 2005), Newton refinement on
  ``det Delta``, multiplicities by the argument principle.
* :mod:`~uavgames.delay.margin`: :func:`delay_margin` - smallest ``tau``
  that puts a root on the imaginary axis, from the crossing condition,
  verified by the roots just below and above; 0 when the system is not
  asymptotically stable at ``tau = 0`` (e.g. ``det(A0 + A1) = 0``: ``s = 0``
  is a root for every delay), never "delay independent".
* :mod:`~uavgames.delay.stability`: :func:`stability_at` - the verdict at one
  delay, a :class:`Stability` (``STABLE``, ``MARGINAL``, ``UNSTABLE``): a root
  with ``|Re s| <= tol = AXIS_RTOL max(1, ||A0|| + ||A1||)`` (distributed
  ``||A0|| + tau ||A1||``), ``AXIS_RTOL = 1e-9`` - the residual level at
  which the root solver accepts a root - is on the imaginary axis, so
  **marginal**, never stable (:func:`axis_tolerance`; the same tolerance
  decides "Hurwitz" in :func:`sup_rho` and "stable at tau = 0" in
  :func:`delay_margin`).
* :mod:`~uavgames.delay.lmi`: :func:`lmi_seed`, :func:`lmi_corrected`,
  :func:`lmi_corrected_tau_max` - Theorem 4's LMI (2.57) as printed (never
  feasible) and the corrected Lyapunov-Krasovskii LMI for the distributed
  delay.
* :mod:`~uavgames.delay.simulate`: :func:`simulate_dde` - RK4 time-domain
  simulation with a constant initial history.

Conventions: roots are sorted by real part, descending (ties: larger
imaginary part first) and repeated according to multiplicity.

Structure (``method='auto'``, the default of :func:`rightmost_roots`,
:func:`characteristic_roots`, :func:`delay_margin`, :func:`sup_rho`,
:func:`stability_at`): ``det Delta`` is factored exactly over the strongly
connected components of the pattern of ``A0 | A1`` and, within each, over the
commuting eigenvalue pairs of a simultaneous real Schur form (e.g. the seed
form (2.48), ``A1 = beta A0``); such a pair has its roots (Lambert W), its
crossings and Theorem 3's radius in closed form (``uavgames.delay._structure``,
``uavgames.delay._scalar``).  ``method='general'`` is the reference path
(only the decoupled blocks, collocation and frequency sweeps), kept for
verification and benchmarks.

The module constants ``MAX_COLLOCATION_SIZE`` (:mod:`~uavgames.delay.roots`),
``MARGINAL_MODULUS`` (:mod:`~uavgames.delay.margin`), ``AXIS_RTOL``
(:mod:`~uavgames.delay.stability`) and ``MAX_STEPS``
(:mod:`~uavgames.delay.simulate`) are re-exported here for reading; to
change one, set it on the module that defines it.
"""

from __future__ import annotations

from uavgames.core.lazy import lazy_exports

#: public name -> module (imported on first use: importing the package, e.g. for one of its modules, stays light)
_WHERE = {
    "validate_tau": "uavgames.delay._common",
    "BetaMaxResult": "uavgames.delay.frequency",
    "SupRhoResult": "uavgames.delay.frequency",
    "beta_max_delay_independent": "uavgames.delay.frequency",
    "sup_rho": "uavgames.delay.frequency",
    "LmiResult": "uavgames.delay.lmi",
    "lmi_corrected": "uavgames.delay.lmi",
    "lmi_corrected_tau_max": "uavgames.delay.lmi",
    "lmi_seed": "uavgames.delay.lmi",
    "MARGINAL_MODULUS": "uavgames.delay.margin",
    "DelayMarginResult": "uavgames.delay.margin",
    "delay_margin": "uavgames.delay.margin",
    "MAX_COLLOCATION_SIZE": "uavgames.delay.roots",
    "RootsResult": "uavgames.delay.roots",
    "characteristic_matrix": "uavgames.delay.roots",
    "characteristic_roots": "uavgames.delay.roots",
    "rightmost_roots": "uavgames.delay.roots",
    "MAX_STEPS": "uavgames.delay.simulate",
    "DDEResult": "uavgames.delay.simulate",
    "simulate_dde": "uavgames.delay.simulate",
    "AXIS_RTOL": "uavgames.delay.stability",
    "Stability": "uavgames.delay.stability",
    "StabilityResult": "uavgames.delay.stability",
    "axis_tolerance": "uavgames.delay.stability",
    "classify_abscissa": "uavgames.delay.stability",
    "stability_at": "uavgames.delay.stability",
}

__getattr__, __dir__ = lazy_exports(__name__, _WHERE)

__all__ = [
    "validate_tau",
    "sup_rho",
    "SupRhoResult",
    "beta_max_delay_independent",
    "BetaMaxResult",
    "characteristic_matrix",
    "characteristic_roots",
    "rightmost_roots",
    "RootsResult",
    "delay_margin",
    "DelayMarginResult",
    "stability_at",
    "StabilityResult",
    "Stability",
    "axis_tolerance",
    "classify_abscissa",
    "lmi_seed",
    "lmi_corrected",
    "lmi_corrected_tau_max",
    "LmiResult",
    "simulate_dde",
    "DDEResult",
    "MAX_COLLOCATION_SIZE",
    "MARGINAL_MODULUS",
    "AXIS_RTOL",
    "MAX_STEPS",
]
