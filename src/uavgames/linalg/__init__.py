"""Verified linear algebra: Riccati and Lyapunov solvers, vectorisation, rank tests.

Every solver checks its inputs (shapes, finiteness, definiteness) and its own
answer (residual, symmetry, definiteness, stability) and raises a named error
from :mod:`uavgames.errors` rather than return NaN or a wrong solution.

Conventions: the Lyapunov equation is ``A'X + XA + Q = 0``; the game ARE is
``PA + A'P - PBR^-1B'P + gamma^-2 PDD'P + Q = 0`` with ``u = -Kx``,
``K = R^-1B'P`` and ``w = Lx``, ``L = gamma^-2 D'P``.
"""

from __future__ import annotations

from uavgames.linalg.checks import (
    as_matrix,
    as_positive_scalar,
    as_square,
    as_vector,
    is_hurwitz,
    is_psd,
    is_symmetric,
    require_pd,
    require_psd,
    require_symmetric,
    spectral_abscissa,
    symmetrize,
)
from uavgames.linalg.lyapunov import lyapunov_residual, solve_lyapunov
from uavgames.linalg.observability import (
    Mode,
    controllability_matrix,
    is_controllable,
    is_detectable,
    is_observable,
    is_stabilizable,
    observability_matrix,
    right_inverse,
    uncontrollable_modes,
    unobservable_modes,
)
from uavgames.linalg.iteration import (
    KleinmanResult,
    PolicyIteration,
    PolicyStep,
    iteration_budget,
    kleinman,
    policy_iteration,
)
from uavgames.linalg.riccati import (
    RiccatiSolution,
    gare_residual,
    hamiltonian_matrix,
    require_stabilizable,
    solve_gare,
    solve_gare_hamiltonian,
)
from uavgames.linalg.vec import (
    commutation_matrix,
    duplication_matrix,
    elimination_matrix,
    quad_basis,
    svec,
    tri_size,
    unsvec,
    unvec,
    unvech,
    vec,
    vech,
)

__all__ = [
    # checks
    "as_matrix",
    "as_positive_scalar",
    "as_square",
    "as_vector",
    "is_hurwitz",
    "is_psd",
    "is_symmetric",
    "require_pd",
    "require_psd",
    "require_symmetric",
    "spectral_abscissa",
    "symmetrize",
    # lyapunov
    "solve_lyapunov",
    "lyapunov_residual",
    # riccati
    "RiccatiSolution",
    "solve_gare",
    "solve_gare_hamiltonian",
    "gare_residual",
    "hamiltonian_matrix",
    "require_stabilizable",
    # policy iteration (Kleinman-type loops) and the Newton-Kleinman solver
    "policy_iteration",
    "PolicyIteration",
    "PolicyStep",
    "iteration_budget",
    "kleinman",
    "KleinmanResult",
    # vec
    "vec",
    "unvec",
    "vech",
    "unvech",
    "svec",
    "unsvec",
    "quad_basis",
    "duplication_matrix",
    "elimination_matrix",
    "commutation_matrix",
    "tri_size",
    # observability / rank tests
    "observability_matrix",
    "controllability_matrix",
    "is_observable",
    "is_controllable",
    "is_stabilizable",
    "is_detectable",
    "uncontrollable_modes",
    "unobservable_modes",
    "Mode",
    "right_inverse",
]
