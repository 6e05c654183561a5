"""The bounded-velocity pursuit-evasion game of seed chapter 3 (3.9)-(3.35): the game, its exact
value, capture analysis and a batched kinematic simulator.

Modules: :mod:`~uavgames.pursuit.game` (3.9-3.19, 3.60), :mod:`~uavgames.pursuit.value` (the exact
value and Theorem 2's conditions), :mod:`~uavgames.pursuit.capture` (Lemma 3, the Nash
inequalities 3.26), :mod:`~uavgames.pursuit.kinematic` (simulation).  Imports no chapter-2 package.
"""

from uavgames.pursuit.capture import (
    Lemma3Bound,
    NashGaps,
    captured,
    check_theorem2,
    lemma3_bound,
    nash_gaps,
)
from uavgames.pursuit.game import (
    PursuitGame,
    diagonal_weights,
    evader_policy,
    hamiltonian,
    hji_residual,
    input_cost,
    input_cost_at_policy,
    pursuer_policy,
    relative_position,
)
from uavgames.pursuit.kinematic import GameExit, KinematicResult, simulate_kinematic
from uavgames.pursuit.value import (
    ExactValue,
    Theorem2Conditions,
    closing_speed,
    exact_value,
    exact_value_gradient,
    hji_scalar,
    nash_policies,
    nash_velocities,
    theorem2_conditions,
)

__all__ = [
    "ExactValue",
    "GameExit",
    "KinematicResult",
    "Lemma3Bound",
    "NashGaps",
    "PursuitGame",
    "Theorem2Conditions",
    "captured",
    "check_theorem2",
    "closing_speed",
    "diagonal_weights",
    "evader_policy",
    "exact_value",
    "exact_value_gradient",
    "hamiltonian",
    "hji_residual",
    "hji_scalar",
    "input_cost",
    "input_cost_at_policy",
    "lemma3_bound",
    "nash_gaps",
    "nash_policies",
    "nash_velocities",
    "pursuer_policy",
    "relative_position",
    "simulate_kinematic",
    "theorem2_conditions",
]
