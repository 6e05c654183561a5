"""Schema of kind ``pursuit``: the bounded-velocity pursuit-evasion game of seed chapter 3."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import model_validator

from uavgames.core.schema import Model, NonNegInt, PosFloat, PosInt, PosVec3, ScenarioHeader, Vec3, no_effect
from uavgames.pursuit.capture import check_theorem2
from uavgames.pursuit.game import PursuitGame

__all__ = ["IrlConfig", "PlayerConfig", "PlayersConfig", "GameConfig", "PursuitSimSettings", "PursuitScenario", "BuiltGame",
           "EVADER_POLICIES"]

#: what the evader plays: ``nash`` (3.18), or ``flee`` -- it ignores the game and runs at its full
#: per-axis speed ``lambda_e`` straight away from the pursuer's start (a constant velocity, open
#: loop: the "sub-optimal" evader of Fig. 17(a), whose policy the seed does not print)
EVADER_POLICIES = ("nash", "flee")


class PlayerConfig(Model):
    """A player's start (Earth frame, z up) [m]."""

    position: Vec3 = (0.0, 0.0, 0.0)


class PlayersConfig(Model):
    pursuer: PlayerConfig = PlayerConfig(position=(0.0, 0.0, 0.0))
    evader: PlayerConfig = PlayerConfig(position=(2.0, 1.5, 1.0))


class IrlConfig(Model):
    """Chapter 3's Algorithm 1 (``game.policy: irl``): reinforcement interval ``T`` (3.43), learning
    rate of (3.45), most games played while learning, and the seed of the restarts."""

    T: PosFloat = 0.01
    alpha: PosFloat = 1e5
    episodes: PosInt = 200
    seed: NonNegInt = 0


class GameConfig(Model):
    """Bounds and weights of (3.11)-(3.13) (per axis) and how the players are simulated."""

    lambda_p: PosFloat = 5.0
    lambda_e: PosFloat = 4.0
    Q: PosVec3 = (3.0, 3.0, 3.0)
    R_p: PosVec3 = (0.1, 0.1, 0.1)
    R_e: PosVec3 = (0.125, 0.125, 0.125)
    capture_radius: PosFloat = 0.25  #: r_p + r_e [m]
    #: ``kinematic`` (3.9) or ``rigid_body``: each player a rigid body (3.1)-(3.2) with thrust along
    #: body x tracking its game velocity with (3.5)-(3.8), attitude by the quaternion route and the
    #: torque (3.59) with attitude feedback, the desired force's upward part kept >= m g / 4
    #: (``pursuit.rigid.simulate_rigid`` defaults; seed-notes P8-P13)
    dynamics: Literal["kinematic", "rigid_body"] = "kinematic"
    #: ``exact``: both players play the exact Nash policies; ``irl``: both play the tanh policies
    #: (3.39) of a critic learned online (:func:`uavgames.pursuit.irl.learn_online`)
    policy: Literal["exact", "irl"] = "exact"
    evader: Literal["nash", "flee"] = "nash"
    irl: IrlConfig = IrlConfig()

    @model_validator(mode="after")
    def _irl(self) -> "GameConfig":
        if self.policy == "exact":
            no_effect(self, ("irl",), "game.", "with game.policy: exact (game.policy: irl uses it)")
        elif self.dynamics != "kinematic" or self.evader != "nash":
            raise ValueError("game.policy: irl learns the critic with both players on it: it needs "
                             "game.dynamics: kinematic and game.evader: nash")
        return self


class PursuitSimSettings(Model):
    """Fixed RK4 step and time limit [s]."""

    dt: PosFloat = 0.01
    t_final: PosFloat = 20.0
    #: keep a sample every sample_dt seconds (a whole multiple of dt) in the result, its log and figures;
    #: null: every step.  The metrics (capture, closest approach, maxima) cover every step whatever it is.
    sample_dt: PosFloat | None = None

    @model_validator(mode="after")
    def _steps(self) -> "PursuitSimSettings":
        if not self.dt <= self.t_final / 10:
            raise ValueError(f"dt = {self.dt:g} s leaves fewer than 10 steps in t_final = {self.t_final:g} s")
        if self.sample_dt is not None:
            ratio = self.sample_dt / self.dt
            if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio) or round(ratio) < 1:
                raise ValueError(f"sample_dt = {self.sample_dt:g} s is not a whole multiple of dt = {self.dt:g} s; "
                                 f"use e.g. {max(1, round(ratio)) * self.dt:g}")
        return self

    @property
    def sample_every(self) -> int:
        return 1 if self.sample_dt is None else int(round(self.sample_dt / self.dt))


@dataclass(frozen=True)
class BuiltGame:
    """The domain objects of a pursuit scenario."""

    game: PursuitGame
    xi_p0: np.ndarray
    xi_e0: np.ndarray
    capture_radius: float
    evader: str
    dynamics: str
    policy: str
    irl: IrlConfig
    dt: float
    t_final: float
    sample_every: int = 1


class PursuitScenario(ScenarioHeader):
    """A pursuit-evasion game (seed chapter 3, Figs 17-19)."""

    kind: Literal["pursuit"]
    players: PlayersConfig = PlayersConfig()
    game: GameConfig = GameConfig()
    sim: PursuitSimSettings = PursuitSimSettings()

    @model_validator(mode="after")
    def _theorem2(self) -> "PursuitScenario":
        """Theorem 2's conditions and the start outside the capture radius, before any compute."""
        g = self.game
        delta0 = np.subtract(self.players.pursuer.position, self.players.evader.position)
        check_theorem2(g.lambda_p, g.lambda_e, g.Q, g.R_p, g.R_e, capture_radius=g.capture_radius, delta0=delta0)
        return self

    def to_domain(self) -> BuiltGame:
        g = self.game
        game = PursuitGame.from_weights(g.lambda_p, g.lambda_e, g.Q, g.R_p, g.R_e)
        return BuiltGame(game, np.array(self.players.pursuer.position, float), np.array(self.players.evader.position,
                         float), g.capture_radius, g.evader, g.dynamics, g.policy, g.irl, self.sim.dt,
                         self.sim.t_final, self.sim.sample_every)


SCHEMA = PursuitScenario  #: the scenario model of kind ``pursuit`` (read by ``core.registry.kind_schema``)
