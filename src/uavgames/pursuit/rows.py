"""``uavgames reproduce`` rows of kind ``pursuit`` (seed chapter 3: Theorem 2, Lemma 3, Figs 17-19)."""

from __future__ import annotations

from typing import Callable

import numpy as np
from scipy.optimize import brentq

from uavgames.core.registry import run_builtin
from uavgames.core.verdict import DIFFERS, Row, verdict
from uavgames.pursuit.capture import lemma3_bound
from uavgames.pursuit.game import hji_residual
from uavgames.pursuit.kinematic import GameExit, simulate_kinematic
from uavgames.pursuit.run import flee_policy

__all__ = ["ROWS", "LEMMA3_STARTS", "LEMMA3_SEED"]

#: Lemma 3 is checked on this many random starts (and the scenario's own), drawn with this seed
LEMMA3_STARTS, LEMMA3_SEED = 200, 3


def row_theorem2() -> Row:
    """Theorem 2: lambda_p > lambda_e and r_e >= r_p => asymptotic capture, on the seed's two games."""
    runs = {name: run_builtin(name) for name in ("pe-5-4", "pe-10-9")}
    conds = {name: r.value.conditions for name, r in runs.items()}
    ok = all(c.seed_holds for c in conds.values()) and all(r.exit_reason is GameExit.CAPTURED for r in runs.values())
    ours = "; ".join(f"{n}: captured at {r.metrics['capture_time_s']:.3f} s" if r.metrics["captured"]
                     else f"{n}: {r.message}" for n, r in runs.items())
    check = ("exact value exists (lambda_p / r_p > lambda_e / r_e per axis): "
             + ", ".join(f"{n} {bool(c.holds)}" for n, c in conds.items())
             + "; the seed's r_e >= r_p is sufficient, not necessary (seed-notes)")
    return Row("Theorem 2: capture under Nash play, pe-5-4 and pe-10-9 (kinematic players)",
               "lambda_p > lambda_e and r_e >= r_p => asymptotic capture", ours, check, verdict(ok),
               equation="Theorem 2, (3.17)-(3.19)", scenario="pe-5-4")


def row_lemma3() -> Row:
    """Lemma 3's capture-time bound (3.35) against measured capture times."""
    r = run_builtin("pe-5-4")
    b = r.config.to_domain()
    g = b.game
    rng = np.random.default_rng(LEMMA3_SEED)
    d0 = rng.uniform(-3.0, 3.0, size=(LEMMA3_STARTS, g.n))
    d0 = d0[np.linalg.norm(d0, axis=1) > 2 * b.capture_radius]
    d0 = np.vstack([(b.xi_p0 - b.xi_e0)[None], d0])
    # the joint Nash policy: one gradient solve per stage for both players
    sims = simulate_kinematic(d0, r.value.velocities, None, b.dt, 60.0, capture_radius=b.capture_radius,
                              sample_every=10**6)
    bound = lemma3_bound(d0, g.lam_p, g.lam_e, g.q, g.r_p, g.r_e, b.capture_radius)
    held = sims.captured & (sims.t_capture <= bound.t_bound)
    slack = float(np.min(bound.t_bound[sims.captured] - sims.t_capture[sims.captured]))
    return Row(f"Lemma 3 capture-time bound (3.35), pe-5-4, the scenario start and {d0.shape[0] - 1} random starts",
               "t_c <= t0 + log(b1 |delta0| / (r_e + r_p)) / b2",
               f"scenario start: measured {r.metrics['capture_time_s']:.3f} s <= bound "
               f"{r.metrics['capture_time_bound_s']:.3f} s; bound holds on {int(held.sum())}/{held.size} starts "
               f"(smallest slack {slack:.3f} s)",
               "constants b1, b2 from the exact value on the sublevel set of V(delta0) (global constants do not "
               "exist: seed-notes)", verdict(bool(held.all())), equation="Lemma 3, (3.34)-(3.35)", scenario="pe-5-4")


def _steady_offset(r) -> float:
    """|delta*| where the Nash pursuer's velocity equals the fleeing evader's constant one, axis by
    axis (the game separates): the closed loop delta' = v_p(delta) - v_e settles there."""
    b = r.config.to_domain()
    v_e = flee_policy(b.xi_p0, b.xi_e0, b.game.lam_e)(np.zeros((1, b.game.n)))[0]
    pol_p, _ = r.value.policies()
    off = np.zeros(b.game.n)
    for j, target in enumerate(v_e):
        if target == 0.0:
            continue

        def gap(s: float, j: int = j, target: float = target) -> float:
            d = np.zeros((1, b.game.n))
            d[0, j] = s
            return float(pol_p(d)[0, j]) - target

        s_hi = -np.sign(target) * 1.0
        while np.sign(gap(s_hi)) == np.sign(gap(0.0)):
            s_hi *= 2.0
        off[j] = brentq(gap, 0.0, s_hi, xtol=1e-12)
    return float(np.linalg.norm(off))


def row_fig17() -> Row:
    """Fig. 17: the Nash pursuer against a Nash evader and against an evader that ignores the game."""
    nash, flee = run_builtin("pe-5-4"), run_builtin("pe-5-4-suboptimal")
    both = nash.exit_reason is GameExit.CAPTURED and flee.exit_reason is GameExit.CAPTURED
    offset = _steady_offset(flee)
    final = float(np.linalg.norm(flee.game.delta[-1, 0]))
    radius = nash.config.game.capture_radius
    return Row("Fig. 17: pursuer (3.17) against the evader (3.18) (b, d) and against an evader that flees at full "
               "speed in a straight line (a, c; the seed does not print its sub-optimal evader), pe-5-4",
               "the pursuer captures in both games",
               f"Nash evader: {nash.message}; fleeing evader: {flee.message} (final |delta| {final:.4f} m)",
               f"the closed loop delta' = v_p*(delta) - v_e settles where v_p* = v_e: |delta*| = {offset:.4f} m "
               f"({'<=' if offset <= radius else '>'} capture radius {radius} m); the Nash pursuer slows as "
               "|delta| shrinks, so it captures only an evader that slows too", verdict(both, DIFFERS),
               equation="Fig. 17, (3.17)-(3.18)", scenario="pe-5-4-suboptimal")


def row_figs18_19() -> Row:
    """Figs 18-19 (a): the game-optimal velocities respect their bounds and solve the HJI along the game."""
    out, ok = [], True
    for name in ("pe-5-4", "pe-10-9"):
        r = run_builtin(name)
        g = r.value.game
        delta = r.game.delta[:, 0]
        live = np.linalg.norm(delta, axis=1) > r.config.game.capture_radius
        res = hji_residual(delta[live], r.value.gradient(delta[live]), g.lam_p, g.lam_e, g.q, g.r_p, g.r_e,
                           relative=True)
        worst = float(np.max(np.abs(res)))
        within = r.metrics["max_speed_pursuer_m_s"] <= g.lam_p and r.metrics["max_speed_evader_m_s"] <= g.lam_e
        ok = ok and within and worst <= 1e-10 and r.exit_reason is GameExit.CAPTURED
        out.append(f"{name}: max |v_p| {r.metrics['max_speed_pursuer_m_s']:.3f} <= {g.lam_p:g}, max |v_e| "
                   f"{r.metrics['max_speed_evader_m_s']:.3f} <= {g.lam_e:g}, relative HJI residual {worst:.1e}")
    return Row("Figs 18-19 (a): game-optimal velocities, pe-5-4 and pe-10-9 (text: lambda_e = 9; a caption says 8)",
               "bounded Nash velocities (3.17)-(3.18) from the HJI (3.19)", "; ".join(out),
               "HJI (3.19) residual of the exact gradient at every sample outside the capture radius",
               verdict(ok), equation="(3.17)-(3.19), Figs 18-19", scenario="pe-10-9")


def row_rigid() -> Row:
    """Section 3.5 / Fig. 18 (b-g): rigid-body players track their game velocities and the pursuer captures."""
    rig, kin = run_builtin("pe-5-4-rigid"), run_builtin("pe-5-4")
    m = rig.metrics
    ok = rig.exit_reason is GameExit.CAPTURED
    return Row("Section 3.5, Fig. 18 (b-g): rigid-body players (thrust along body x, quaternion attitude, torque "
               "(3.59)) on pe-5-4", "the players track the game-optimal velocities and the pursuer captures",
               f"{rig.message} (kinematic players: {kin.metrics['capture_time_s']:.3f} s); velocity error at the end "
               f"{m['final_velocity_error_m_s']:.3f} m/s, largest attitude error {m['max_attitude_error_rad']:.1e} rad",
               "the desired force reverses when the Nash play brakes a climb faster than g: its upward part is kept "
               ">= m g / 4 (seed-notes P11), so tracking lags while that floor is active", verdict(ok),
               equation="(3.1)-(3.8), (3.47)-(3.59)", scenario="pe-5-4-rigid")


def row_irl() -> Row:
    """Algorithm 1 (3.36)-(3.45): the critic learned online against the exact gradient."""
    r = run_builtin("pe-5-4-irl")
    m = r.metrics
    ok = m["captured"] and m["critic_grad_rel_error"] <= 0.02
    return Row("Algorithm 1 (on-policy IRL, (3.36)-(3.45)), pe-5-4: critic learned while the game is played",
               "the critic converges to the HJI solution and the pursuer captures while learning",
               f"{m['irl_games']} games (converged: {m['irl_converged']}); first game {r.message}; final critic's "
               f"gradient within {100 * m['critic_grad_rel_error']:.2f} % of the exact one on every state visited",
               "exact gradient from the per-axis HJI (pursuit.value); one game alone is not enough "
               "(persistence of excitation fails, seed-notes P16)", verdict(ok), equation="(3.36)-(3.45)",
               scenario="pe-5-4-irl")


ROWS: dict[str, Callable[[], Row]] = {
    "pursuit-theorem2": row_theorem2,
    "pursuit-lemma3": row_lemma3,
    "pursuit-fig17": row_fig17,
    "pursuit-figs18-19": row_figs18_19,
    "pursuit-rigid": row_rigid,
    "pursuit-irl": row_irl,
}
