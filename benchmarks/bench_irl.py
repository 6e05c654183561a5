"""On-policy IRL critic (seed section 3.4, Algorithm 1): wall time for the critic to converge.

For each seed of the restarts, ``learn_online`` on pe-5-4 (T = dt = 0.01 s, alpha = 1e5) runs until
its own stop rule (weights settled, ``tol`` over ``patience`` episodes; no exact value used); printed:
wall time, episodes, integration steps and time per step, the gradient error against the exact value
on every visited state and on the scenario's own first game, the TD residual of the first and the last
episode, and for the first seed the weight history at a few episode ends.  Then pe-10-8 and pe-10-9
(the seed's other games) with one seed.

    python benchmarks/bench_irl.py [--seeds 5]
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import time

import numpy as np

from uavgames.core.registry import load_scenario
from uavgames.pursuit import ExactValue, PursuitGame
from uavgames.pursuit.irl import critic_grad_rel_error, learn_online

ALPHA, T = 1e5, 0.01


def _run(game, xp0, xe0, seed: int, radius: float):
    t0 = time.perf_counter()
    r = learn_online(game, xp0, xe0, T=T, dt=T, t_final=20.0, capture_radius=radius, alpha=ALPHA, episodes=500,
                     rng=np.random.default_rng(seed))
    return r, time.perf_counter() - t0


def _line(name: str, seed: int, r, wall: float, ev: ExactValue, radius: float) -> str:
    return (f"{name:8s} seed {seed}: {wall:6.2f} s  {r.n_episodes:4d} episodes  {r.t.size:6d} steps "
            f"({1e6 * wall / r.t.size:5.0f} us/step)  converged {r.converged}  all captured {bool(r.captured.all())}  "
            f"grad error all {critic_grad_rel_error(r, ev, radius):.2e}  first game "
            f"{critic_grad_rel_error(r, ev, radius, episode=0):.2e}  TD rel first {r.td_rms(0):.1e} last "
            f"{r.td_rms(r.n_episodes - 1):.1e}")


def _history(r) -> None:
    print("weight history (raw weights at episode ends):")
    print("  episode  " + "  ".join(f"{lab.split(': ')[1]:>10s}" for lab in r.basis.labels))
    for k in sorted({0, 1, 5, 10, 20, 30, 40, r.n_episodes // 2, r.n_episodes} & set(range(r.n_episodes + 1))):
        print(f"  {k:7d}  " + "  ".join(f"{w:10.4f}" for w in r.episode_weights[k]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    args = ap.parse_args()
    b = load_scenario("pe-5-4").to_domain()
    ev = ExactValue.of_game(b.game)
    walls = []
    for seed in range(args.seeds):
        r, wall = _run(b.game, b.xi_p0, b.xi_e0, seed, b.capture_radius)
        walls.append(wall)
        print(_line("pe-5-4", seed, r, wall, ev, b.capture_radius))
        if seed == 0:
            first = r
    print(f"pe-5-4: median wall time to converge {np.median(walls):.2f} s over {args.seeds} seeds")
    _history(first)
    for name, lam_e in (("pe-10-8", 8.0), ("pe-10-9", 9.0)):
        game = PursuitGame.from_weights(10.0, lam_e, b.game.q, b.game.r_p, b.game.r_e)
        r, wall = _run(game, b.xi_p0, b.xi_e0, 0, b.capture_radius)
        print(_line(name, 0, r, wall, ExactValue.of_game(game), b.capture_radius))


if __name__ == "__main__":
    main()
