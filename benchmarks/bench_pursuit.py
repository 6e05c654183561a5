"""Game steps per second of the pursuit-evasion simulators: kinematic players vs rigid-body players.

One game-step = one RK4 step (dt = 10 ms, the pe-5-4 scenario's) of one game, both players.
Kinematic: ``simulate_kinematic`` with the exact Nash policies (the joint ``ExactValue.velocities``,
one gradient solve per stage).  Rigid body: ``simulate_rigid`` (13 states per player, Nash set-points
with three exact derivatives, quaternion attitude, torque law), same game, same starts.  Starts are
random 4-8 m apart so that no game is captured inside the timed horizon.  Every row runs in this one
process: read the ratios (absolute numbers drift on shared machines).

    python benchmarks/bench_pursuit.py [--games 1 10000] [--t-final 0.5]
"""

from __future__ import annotations

import argparse

import numpy as np

from uavgames.core.registry import load_scenario
from uavgames.pursuit.kinematic import simulate_kinematic
from uavgames.pursuit.rigid import simulate_rigid
from uavgames.pursuit.value import ExactValue
from _timing import timed


def starts(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    xp = rng.normal(size=(n, 3))
    d = rng.normal(size=(n, 3))
    xe = xp + d / np.linalg.norm(d, axis=1, keepdims=True) * rng.uniform(4.0, 8.0, size=(n, 1))
    return xp, xe



def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--games", type=int, nargs="+", default=[1, 10000])
    ap.add_argument("--t-final", type=float, default=0.5, help="simulated seconds per run")
    args = ap.parse_args()
    b = load_scenario("pe-5-4").to_domain()
    ev = ExactValue.of_game(b.game)
    dt, steps = b.dt, round(args.t_final / b.dt)
    every = steps  # store the first and last samples only: time the dynamics, not the copies
    rng = np.random.default_rng(0)
    print(f"pe-5-4, dt = {dt:g} s, {steps} steps per game")
    print(f"{'games':>7} {'kinematic game-steps/s':>23} {'rigid game-steps/s':>19} {'kinematic / rigid':>18}")
    for n in args.games:
        xp, xe = starts(n, rng)
        tk, rk = timed(lambda xp=xp, xe=xe: simulate_kinematic((xp, xe), ev.velocities, None, dt, args.t_final,
                                                               capture_radius=b.capture_radius, sample_every=every))
        tr, rr = timed(lambda xp=xp, xe=xe: simulate_rigid(ev, xp, xe, dt=dt, t_final=args.t_final,
                                                           capture_radius=b.capture_radius, sample_every=every))
        assert not rk.captured.any() and not rr.captured.any()
        print(f"{n:>7} {n * steps / tk:>23.4g} {n * steps / tr:>19.4g} {tr / tk:>18.1f}")


if __name__ == "__main__":
    main()
