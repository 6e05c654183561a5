"""The bounded-velocity pursuit-evasion game of seed chapter 3 (3.9)-(3.35): the game, its exact
value, capture analysis and a batched kinematic simulator.

Modules: :mod:`~uavgames.pursuit.game` (3.9-3.19, 3.60), :mod:`~uavgames.pursuit.value` (the exact
value and Theorem 2's conditions), :mod:`~uavgames.pursuit.capture` (Lemma 3, the Nash
inequalities 3.26), :mod:`~uavgames.pursuit.kinematic` (simulation).  Imports no chapter-2 package.
"""

from uavgames.core.lazy import lazy_exports

#: public name -> module (imported on first use: importing the package, e.g. for one of its modules, stays light)
_WHERE = {
    "Lemma3Bound": "uavgames.pursuit.capture",
    "NashGaps": "uavgames.pursuit.capture",
    "captured": "uavgames.pursuit.capture",
    "check_theorem2": "uavgames.pursuit.capture",
    "lemma3_bound": "uavgames.pursuit.capture",
    "nash_gaps": "uavgames.pursuit.capture",
    "PursuitGame": "uavgames.pursuit.game",
    "diagonal_weights": "uavgames.pursuit.game",
    "evader_policy": "uavgames.pursuit.game",
    "hamiltonian": "uavgames.pursuit.game",
    "hji_residual": "uavgames.pursuit.game",
    "input_cost": "uavgames.pursuit.game",
    "input_cost_at_policy": "uavgames.pursuit.game",
    "pursuer_policy": "uavgames.pursuit.game",
    "relative_position": "uavgames.pursuit.game",
    "GameExit": "uavgames.pursuit.kinematic",
    "KinematicResult": "uavgames.pursuit.kinematic",
    "simulate_kinematic": "uavgames.pursuit.kinematic",
    "ExactValue": "uavgames.pursuit.value",
    "Theorem2Conditions": "uavgames.pursuit.value",
    "closing_speed": "uavgames.pursuit.value",
    "exact_value": "uavgames.pursuit.value",
    "exact_value_gradient": "uavgames.pursuit.value",
    "hji_scalar": "uavgames.pursuit.value",
    "nash_policies": "uavgames.pursuit.value",
    "nash_velocities": "uavgames.pursuit.value",
    "theorem2_conditions": "uavgames.pursuit.value",
}

__getattr__, __dir__ = lazy_exports(__name__, _WHERE)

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
