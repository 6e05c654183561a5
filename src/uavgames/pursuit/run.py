"""Kind ``pursuit``: run a game -> frozen :class:`PursuitRun`; write its log, figures and summary."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from uavgames.core.registry import Progress
from uavgames.core.result import RunResult, write_summary
from uavgames.pursuit.capture import Lemma3Bound, lemma3_bound
from uavgames.pursuit.figures import pursuit_figures
from uavgames.pursuit.irl import IrlResult, critic_grad_rel_error, learn_online
from uavgames.pursuit.kinematic import GameExit, KinematicResult, simulate_kinematic
from uavgames.pursuit.log import write_pursuit_mcap
from uavgames.pursuit.rigid import RigidResult, simulate_rigid
from uavgames.pursuit.schema import BuiltGame
from uavgames.pursuit.value import ExactValue

__all__ = ["PursuitRun", "run", "write", "flee_policy", "flee_velocity"]


@dataclass(frozen=True, eq=False)
class PursuitRun(RunResult):
    """One game: the kinematic trajectories, the exact value it was played with, the Lemma 3 bound.

    Metrics: ``captured`` (bool), ``capture_time_s`` (``None`` when not captured),
    ``capture_time_bound_s`` (Lemma 3 (3.35) under kinematic Nash play; ``None`` when the evader
    does not play Nash or the players are rigid bodies, where the lemma says nothing), ``min_distance_m``, ``initial_distance_m``,
    ``value_at_start`` (``V(delta0)``), ``max_speed_pursuer_m_s`` / ``max_speed_evader_m_s``
    (largest per-axis speed: at most ``lambda`` for kinematic players); rigid bodies add
    ``max_velocity_error_m_s``, ``final_velocity_error_m_s`` (tracking of the game velocity,
    (3.5)), ``max_attitude_error_rad`` and ``max_torque_N_m``; ``game.policy: irl`` adds
    ``critic_grad_rel_error`` (final critic against the exact gradient, max over every state the
    games visited outside the capture radius), ``irl_games`` and ``irl_converged``; the trajectory,
    log and figures are then those of the first game, the scenario's own, played while learning.
    """

    game: KinematicResult | RigidResult | None = None
    value: ExactValue | None = None
    bound: Lemma3Bound | None = None
    #: ``game.policy: irl``: the whole learning run (every game played, weight history)
    irl: IrlResult | None = None


def flee_velocity(xi_p0: np.ndarray, xi_e0: np.ndarray, lam_e: float) -> np.ndarray:
    """The evader that ignores the game: full per-axis speed ``lambda_e`` straight away from the
    pursuer's start, ``v_e = lambda_e (xi_e0 - xi_p0) / |xi_e0 - xi_p0|_inf`` (constant)."""
    away = np.asarray(xi_e0, float) - np.asarray(xi_p0, float)
    return lam_e * away / np.max(np.abs(away))


def flee_policy(xi_p0: np.ndarray, xi_e0: np.ndarray, lam_e: float):
    """:func:`flee_velocity` as a policy ``delta -> v_e`` for the kinematic simulator."""
    v = flee_velocity(xi_p0, xi_e0, lam_e)

    def policy(delta: np.ndarray) -> np.ndarray:
        return np.broadcast_to(v, np.shape(delta)).copy()

    return policy


def _metrics(b: BuiltGame, g: KinematicResult | RigidResult, bound: Lemma3Bound | None, ev: ExactValue) -> dict:
    delta0 = b.xi_p0 - b.xi_e0
    extra = {} if b.dynamics == "kinematic" else {
        "max_velocity_error_m_s": float(np.max(g.velocity_error)),
        "final_velocity_error_m_s": float(np.max(g.velocity_error[-1])),
        "max_attitude_error_rad": float(np.max(g.attitude_error)),
        "max_torque_N_m": float(np.max(np.abs(g.torque)))}
    return {
        "captured": bool(g.captured[0]),
        "capture_time_s": float(g.t_capture[0]) if g.captured[0] else None,
        "capture_time_bound_s": None if bound is None else float(bound.t_bound[0]),
        "min_distance_m": float(g.min_distance[0]),
        "initial_distance_m": float(np.linalg.norm(delta0)),
        "value_at_start": float(ev.value(delta0)),
        "max_speed_pursuer_m_s": float(np.max(np.abs(g.v_p))),
        "max_speed_evader_m_s": float(np.max(np.abs(g.v_e))),
        **extra,
    }


def _first_game(r: IrlResult, radius: float) -> KinematicResult:
    """The scenario's own game (episode 0) of a learning run, as a one-game :class:`KinematicResult`."""
    k = r.episode == 0
    caught = bool(r.captured[0])
    d = np.linalg.norm(r.delta[k], axis=-1)
    one = {name: getattr(r, name)[k][:, None] for name in ("xi_p", "xi_e", "v_p", "v_e")}
    return KinematicResult(t=r.t[k], **one, exit_reason=(GameExit.CAPTURED if caught else GameExit.TIME_LIMIT,),
                           captured=np.array([caught]), t_capture=np.array([r.t_capture[0]]),
                           t_end=np.array([r.t_end[0]]), xi_p_end=one["xi_p"][-1], xi_e_end=one["xi_e"][-1],
                           min_distance=np.array([min(d.min(), radius) if caught else d.min()]),  # event on the sphere
                           capture_radius=radius, dt=r.dt)


def _learn(b: BuiltGame, ev: ExactValue) -> tuple[KinematicResult, IrlResult, dict]:
    c = b.irl
    r = learn_online(b.game, b.xi_p0, b.xi_e0, T=c.T, dt=b.dt, t_final=b.t_final, capture_radius=b.capture_radius,
                     alpha=c.alpha, episodes=c.episodes, rng=np.random.default_rng(c.seed))
    extra = {"critic_grad_rel_error": float(critic_grad_rel_error(r, ev, b.capture_radius)),
             "irl_games": int(r.n_episodes), "irl_converged": bool(r.converged)}
    return _first_game(r, b.capture_radius), r, extra


def run(scn, progress: Progress | None = None) -> PursuitRun:
    """Play the game: the exact Nash pursuer (3.17) against the chosen evader, or both players on a
    critic learned online (``game.policy: irl``)."""
    b = scn.to_domain()
    ev = ExactValue.of_game(b.game)
    learned, extra = None, {}
    if b.policy == "irl":
        g, learned, extra = _learn(b, ev)
    elif b.dynamics == "rigid_body":
        v_e = None if b.evader == "nash" else flee_velocity(b.xi_p0, b.xi_e0, b.game.lam_e)
        g = simulate_rigid(ev, b.xi_p0[None], b.xi_e0[None], dt=b.dt, t_final=b.t_final,
                           capture_radius=b.capture_radius, evader_velocity=v_e)
    else:
        if b.evader == "flee":
            pol_p, pol_e = ev.policies()[0], flee_policy(b.xi_p0, b.xi_e0, b.game.lam_e)
        else:  # both Nash: one joint policy, one gradient solve per stage (the same numbers as the pair)
            pol_p, pol_e = ev.velocities, None
        g = simulate_kinematic((b.xi_p0[None], b.xi_e0[None]), pol_p, pol_e, b.dt, b.t_final,
                               capture_radius=b.capture_radius)
    bound = None
    if b.evader == "nash" and b.dynamics == "kinematic" and b.policy == "exact":  # Lemma 3: kinematic Nash play
        bound = lemma3_bound((b.xi_p0 - b.xi_e0)[None], b.game.lam_p, b.game.lam_e, b.game.q, b.game.r_p,
                             b.game.r_e, b.capture_radius)
    if progress is not None:
        progress(1.0)
    reason = g.exit_reason[0]
    message = (f"captured at t = {g.t_capture[0]:.6g} s" if reason is GameExit.CAPTURED
               else f"{reason.value} at t = {g.t_end[0]:.6g} s, closest approach {g.min_distance[0]:.4g} m")
    metrics = {**_metrics(b, g, bound, ev), **extra}  # over every step, before the samples are thinned
    return PursuitRun(scn, reason, message, metrics, game=thin(g, b.sample_every), value=ev, bound=bound, irl=learned)


def thin(g: KinematicResult | RigidResult, every: int) -> KinematicResult | RigidResult:
    """``g`` with every ``every``-th stored step and the last (as the simulators' ``sample_every`` keeps)."""
    if every == 1:
        return g
    k = g.t.shape[0]
    keep = np.flatnonzero((np.arange(k) % every == 0) | (np.arange(k) == k - 1))
    arrays = {f.name: getattr(g, f.name)[keep] for f in dataclasses.fields(g)
              if isinstance(getattr(g, f.name), np.ndarray) and getattr(g, f.name).shape[:1] == (k,)
              and f.name not in ("captured", "t_capture", "t_end", "min_distance")}
    return dataclasses.replace(g, **arrays)


def write(result: PursuitRun, out_dir: Path) -> list[Path]:
    """MCAP log (``/pursuer/pose``, ``/evader/pose``, ``/game/state``, ``/run/summary``), figures
    like Figs 17-18 and ``<name>-summary.json``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [write_pursuit_mcap(result, out_dir)]
    paths += pursuit_figures(result, out_dir)
    return paths + [write_summary(result, out_dir)]
