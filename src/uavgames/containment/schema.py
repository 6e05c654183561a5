"""Schema of kind ``containment``: the multi-leader / multi-follower output containment game of
seed chapter 5 on quadrotors.

Shapes are checked against each other (N followers from ``graph.follower_adjacency``, M leaders
from ``graph.leader_pinning``) and Assumption 9 before any compute; the GAREs are solved in
:meth:`ContainmentScenario.to_domain` (which raises on Theorem 10's PSD condition) before the
simulation starts.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Optional

import numpy as np
from pydantic import model_validator

from uavgames.constants import G
from uavgames.containment.game import ContainmentDesign, check_plant, design
from uavgames.containment.graphs import ContainmentGraph
from uavgames.containment.simulate import SimSettings, hover_plant_matrices
from uavgames.core.schema import Bool, FiniteFloat, Matrix, Model, PosFloat, ScenarioHeader, no_effect
from uavgames.models.quadrotor import QuadrotorParams
from uavgames.sim.integrate import whole_multiple

__all__ = ["ContainmentScenario", "BuiltContainment", "PlantConfig", "GraphConfig", "GainsConfig",
           "ContainmentSimConfig", "SEED_Q", "SEED_R", "SEED_C"]

#: (5.57)
SEED_Q = (0.1, 0.1, 0.1, 5.0, 5.0, 5.0)
SEED_R = (10.0, 10.0, 10.0, 10.0)
SEED_C = (0.333, 1.5, 3.0, 3.0)


def _matrix(name: str, v, shape: tuple[int, int]) -> np.ndarray:
    """A diagonal given as a list, or the full matrix."""
    a = np.asarray(v, float)
    if a.ndim == 1 and a.shape == (shape[0],) and shape[0] == shape[1]:
        return np.diag(a)
    if a.shape != shape:
        raise ValueError(f"{name} must be a {shape[0]} x {shape[1]} matrix"
                         + (f" or its diagonal ({shape[0]} numbers)" if shape[0] == shape[1] else "")
                         + f"; got shape {a.shape}")
    return a


class PlantConfig(Model):
    """The hover model (5.55) of every agent: mass [kg] (in ``B`` and the nonlinear quadrotor),
    gravity, output matrix ``C`` (q x 6, full row rank; default ``I_6``) and disturbance matrix
    ``D`` (6 x p; default ``e_6``: a vertical acceleration)."""

    mass: PosFloat = 0.467
    g: PosFloat = G
    C: Optional[Matrix] = None
    D: Matrix = [[0.0], [0.0], [0.0], [0.0], [0.0], [1.0]]

    def matrices(self) -> tuple[np.ndarray, ...]:
        A, B = hover_plant_matrices(self.mass, self.g)
        C = np.eye(6) if self.C is None else np.asarray(self.C, float)
        return A, B, C, np.asarray(self.D, float)


class GraphConfig(Model):
    """``follower_adjacency`` (N x N): ``a_ij > 0`` when follower i listens to follower j;
    ``leader_pinning`` (N x M): ``g_ij > 0`` when follower i listens to leader j.  Default (5.56)."""

    follower_adjacency: Matrix = [[0, 0, 0, 0], [1, 0, 0, 0], [0, 1, 0, 0], [1, 0, 1, 0]]
    leader_pinning: Matrix = [[1, 1, 1], [0, 0, 0], [0, 0, 0], [0, 0, 0]]


class GainsConfig(Model):
    """Weights of (5.17) (``Q`` 6 x 6 or its diagonal, ``R`` 4 x 4 or its diagonal, the same for every
    follower), ``gamma`` and the coupling gains ``c`` (one per follower; ``null``: ``c_i = 1 /
    lambda_i`` of (5.47)).  Defaults: (5.57)."""

    Q: Matrix | list[FiniteFloat] = list(SEED_Q)
    R: Matrix | list[FiniteFloat] = list(SEED_R)
    gamma: PosFloat = 3.0
    c: Optional[list[PosFloat]] = list(SEED_C)


class LeadersConfig(Model):
    positions: Matrix = [[0.0, 0.0, 1.0], [2.0, 0.0, 1.5], [1.0, 2.0, 2.0]]  #: M x 3 [m], static


class FollowersConfig(Model):
    initial_positions: Matrix = [[-1.0, -1.0, 0.5], [3.0, -1.0, 1.0], [3.0, 3.0, 1.5], [-1.0, 3.0, 2.0]]  #: N x 3 [m]


class DisturbanceConfig(Model):
    """``worst_case``: a worst-case disturbance on the well-informed followers; ``form``: ``seed`` --
    ``w_i = -N_i xi_i`` as simulated in section 5.4 -- or ``game`` -- the local game's worst case (5.21)
    ``w_i = gamma^-2 D'P_i delta_i`` on the follower's distance from its Lemma-3 target (seed-notes C7)."""

    worst_case: Bool = True
    form: Literal["seed", "game"] = "seed"

    @model_validator(mode="after")
    def _form(self) -> "DisturbanceConfig":
        if not self.worst_case:
            no_effect(self, ("form",), "disturbance.", "with disturbance.worst_case: false")
        return self


class ContainmentSimConfig(Model):
    """``dynamics``: ``nonlinear`` (chapter-2 quadrotor, rotors, inner PID loop) or ``lti`` (5.55).
    Times in seconds; ``dt`` divides ``control_dt``, ``control_dt`` divides ``sample_dt`` and
    ``t_final``; ``tilt_limit`` bounds the roll and pitch set points [rad]; ``yaw`` is ``c_psi``."""

    dynamics: Literal["nonlinear", "lti"] = "nonlinear"
    t_final: PosFloat = 60.0
    dt: PosFloat = 0.002
    control_dt: PosFloat = 0.002
    sample_dt: PosFloat = 0.02
    tilt_limit: PosFloat = float(np.pi / 6)
    yaw: FiniteFloat = 0.0

    @model_validator(mode="after")
    def _rates(self) -> "ContainmentSimConfig":
        whole_multiple(self.control_dt, self.dt, "sim.control_dt", "sim.dt")
        whole_multiple(self.sample_dt, self.control_dt, "sim.sample_dt", "sim.control_dt")
        whole_multiple(self.t_final, self.sample_dt, "sim.t_final", "sim.sample_dt")
        if not self.tilt_limit < np.pi / 2:
            raise ValueError(f"sim.tilt_limit = {self.tilt_limit:g} rad must be below pi/2 (the Euler angles are "
                             "singular there); the seed uses pi/6")
        return self


@dataclass(frozen=True, eq=False)
class BuiltContainment:
    design: ContainmentDesign
    leaders: np.ndarray  #: (M, 3)
    followers: np.ndarray  #: (N, 3)
    sim: SimSettings
    params: QuadrotorParams


class ContainmentScenario(ScenarioHeader):
    """A multi-leader / multi-follower containment game (seed chapter 5, Figs 27-33)."""

    kind: Literal["containment"]
    plant: PlantConfig = PlantConfig()
    graph: GraphConfig = GraphConfig()
    gains: GainsConfig = GainsConfig()
    leaders: LeadersConfig = LeadersConfig()
    followers: FollowersConfig = FollowersConfig()
    disturbance: DisturbanceConfig = DisturbanceConfig()
    sim: ContainmentSimConfig = ContainmentSimConfig()

    @model_validator(mode="after")
    def _consistent(self) -> "ContainmentScenario":
        """Shapes against each other, the plant's rank conditions and Assumption 9, before any compute."""
        graph = self.graph_domain()  # shapes, signs, self loops
        N, M = graph.n_followers, graph.n_leaders
        lp = np.asarray(self.leaders.positions, float)
        if lp.shape != (M, 3):
            raise ValueError(f"leaders.positions must be M x 3 = {M} x 3 (one row per column of "
                             f"graph.leader_pinning); got shape {lp.shape}")
        fp = np.asarray(self.followers.initial_positions, float)
        if fp.shape != (N, 3):
            raise ValueError(f"followers.initial_positions must be N x 3 = {N} x 3 (one row per follower of "
                             f"graph.follower_adjacency); got shape {fp.shape}")
        if self.gains.c is not None and len(self.gains.c) != N:
            raise ValueError(f"gains.c needs one coupling gain per follower ({N}); got {len(self.gains.c)} "
                             "(or null for c_i = 1 / lambda_i)")
        A, B, C, D = self.plant.matrices()
        if C.ndim != 2 or C.shape[1] != 6:
            raise ValueError(f"plant.C must be q x 6 (it measures the position/velocity state); got shape {C.shape}")
        if D.ndim != 2 or D.shape[0] != 6:
            raise ValueError(f"plant.D must be 6 x p; got shape {D.shape}")
        _matrix("gains.Q", self.gains.Q, (6, 6))
        _matrix("gains.R", self.gains.R, (4, 4))
        check_plant(A, B, C, D)
        graph.require_assumption9()
        return self

    def graph_domain(self) -> ContainmentGraph:
        return ContainmentGraph(np.asarray(self.graph.follower_adjacency, float),
                                np.asarray(self.graph.leader_pinning, float))

    def design_domain(self) -> ContainmentDesign:
        """The followers' GAREs and gains (raises :class:`~uavgames.errors.DesignConditionError` when
        Theorem 10's ``Qtilde_i`` is not PSD)."""
        graph = self.graph_domain()
        plant = check_plant(*self.plant.matrices())
        c = (1.0 / graph.node_lambdas()) if self.gains.c is None else np.asarray(self.gains.c, float)
        return design(plant, graph, _matrix("gains.Q", self.gains.Q, (6, 6)), _matrix("gains.R", self.gains.R, (4, 4)),
                      self.gains.gamma, c)

    def to_domain(self) -> BuiltContainment:
        s = self.sim
        settings = SimSettings(t_final=s.t_final, dt=s.dt, control_dt=s.control_dt, sample_dt=s.sample_dt,
                               dynamics=s.dynamics, tilt_limit=s.tilt_limit, yaw=s.yaw,
                               worst_case=self.disturbance.worst_case, worst_case_form=self.disturbance.form)
        return BuiltContainment(self.design_domain(), np.asarray(self.leaders.positions, float),
                                np.asarray(self.followers.initial_positions, float), settings,
                                QuadrotorParams(mass=self.plant.mass, g=self.plant.g))


SCHEMA = ContainmentScenario  #: the scenario model of kind ``containment`` (read by ``core.registry.kind_schema``)
