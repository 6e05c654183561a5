"""Schema of kind ``formation``: leader-follower formation over a digraph (seed sections 2.3-2.5)."""

from __future__ import annotations

from typing import Literal

from pydantic import model_validator

from uavgames.core.schema import (Bool, FiniteFloat, Model, NonNegFloat, NonNegInt, PosFloat, Probability, ScenarioHeader,
                                  Vec3, no_effect)
from uavgames.formation.build import BuiltFormation, build_formation
from uavgames.single.schema import GainsConfig, SimSettings, TrajectoryConfig, VehicleConfig

__all__ = ["GraphConfig", "DelayConfig", "LossConfig", "LinksConfig", "SeedFormConfig", "FormationInitial",
           "FormationScenario"]


class GraphConfig(Model):
    """Follower adjacency ``a_ij`` (i listens to j) and pinning gains ``g_i``."""

    adjacency: list[list[NonNegFloat]]
    pinning: list[NonNegFloat]


class DelayConfig(Model):
    """Link delays (see :class:`~uavgames.formation.links.DelaySpec`)."""

    kind: Literal["constant", "per-link", "sinusoid"] = "constant"
    tau: NonNegFloat = 0.0
    per_link: list[list[NonNegFloat]] | None = None
    leader: list[NonNegFloat] | None = None
    amplitude: NonNegFloat = 0.0
    period: PosFloat = 1.0

    @model_validator(mode="after")
    def _square(self) -> "DelayConfig":
        if self.per_link is not None and any(len(r) != len(self.per_link) for r in self.per_link):
            raise ValueError(f"per_link must be a square N x N matrix of delays tau_ij; row lengths "
                             f"{[len(r) for r in self.per_link][:10]}")
        uses = {"constant": ("tau",), "per-link": ("per_link", "leader"), "sinusoid": ("tau", "amplitude", "period")}
        unused = tuple(f for f in ("tau", "per_link", "leader", "amplitude", "period") if f not in uses[self.kind])
        no_effect(self, unused, "links.delay.", f"with links.delay.kind: {self.kind} (constant uses tau; per-link "
                  "uses per_link and leader; sinusoid uses tau, amplitude and period)")
        return self


class LossConfig(Model):
    """Packet loss (see :class:`~uavgames.formation.links.LossSpec`)."""

    kind: Literal["none", "bernoulli", "gilbert-elliott"] = "none"
    p: Probability = 0.0
    p_gb: Probability = 0.0
    p_bg: Probability = 1.0
    loss_good: Probability = 0.0
    loss_bad: Probability = 1.0

    @model_validator(mode="after")
    def _used(self) -> "LossConfig":
        uses = {"none": (), "bernoulli": ("p",), "gilbert-elliott": ("p_gb", "p_bg", "loss_good", "loss_bad")}
        unused = tuple(f for f in ("p", "p_gb", "p_bg", "loss_good", "loss_bad") if f not in uses[self.kind])
        no_effect(self, unused, "links.loss.", f"with links.loss.kind: {self.kind} (bernoulli uses p; "
                  "gilbert-elliott uses p_gb, p_bg, loss_good and loss_bad)")
        return self


class LinksConfig(Model):
    """Communication model of the physical (per-link) formation simulation."""

    delay: DelayConfig = DelayConfig()
    loss: LossConfig = LossConfig()
    packet_period: PosFloat | None = None
    leader_accel: Literal["all", "pinned", "none"] = "all"
    seed: NonNegInt = 0

    @model_validator(mode="after")
    def _seed_used(self) -> "LinksConfig":
        if self.loss.kind == "none" and self.delay.kind != "sinusoid":
            no_effect(self, ("seed",), "links.", "without random packet loss or a sinusoid delay (the seed draws "
                      "the losses and the delay phases)")
        return self


class SeedFormConfig(Model):
    """Also simulate the seed's linear error equation (2.48) or (2.52) with delay ``tau``."""

    enabled: Bool = False
    form: Literal["retarded", "distributed"] = "retarded"
    beta: FiniteFloat = 1.0
    tau: NonNegFloat = 0.0
    t_final: PosFloat = 60.0


class FormationInitial(Model):
    """Leader start and each follower's initial position error w.r.t. its slot."""

    leader_position: Vec3 = (0.0, 0.0, 1.0)
    follower_error: list[Vec3] | None = None


class FormationScenario(ScenarioHeader):
    """Leader-follower formation over a digraph (seed section 2.3-2.5, Figs 6-8, 12-15)."""

    kind: Literal["formation"]
    vehicle: VehicleConfig = VehicleConfig()
    gains: GainsConfig = GainsConfig()
    leader: TrajectoryConfig = TrajectoryConfig()
    graph: GraphConfig
    offsets: list[Vec3] | list[FiniteFloat]
    initial: FormationInitial = FormationInitial()
    links: LinksConfig = LinksConfig()
    seed_form: SeedFormConfig = SeedFormConfig()
    sim: SimSettings = SimSettings()

    @model_validator(mode="after")
    def _shapes(self) -> "FormationScenario":
        n = len(self.graph.adjacency)
        if any(len(r) != n for r in self.graph.adjacency):
            raise ValueError(f"graph.adjacency must be square N x N; rows have lengths "
                             f"{[len(r) for r in self.graph.adjacency][:10]}")
        if len(self.graph.pinning) != n:
            raise ValueError(f"graph.pinning needs {n} entries (one g_i per follower), got {len(self.graph.pinning)}")
        off = self.offsets
        if not (len(off) == n and all(isinstance(o, tuple) for o in off)) and not (
                len(off) == 3 * n and all(isinstance(o, float) for o in off)):
            raise ValueError(f"offsets must be {n} triples [dx, dy, dz] or {3 * n} numbers stacked as in (2.58); "
                             f"got {len(off)} entries")
        if self.initial.follower_error is not None and len(self.initial.follower_error) != n:
            raise ValueError(f"initial.follower_error needs {n} triples, got {len(self.initial.follower_error)}")
        return self

    def to_domain(self) -> BuiltFormation:
        """Vehicle stack, graph, formation, law (links) and initial states."""
        return build_formation(self)


SCHEMA = FormationScenario  #: the scenario model of kind ``formation`` (read by ``core.registry.kind_schema``)
