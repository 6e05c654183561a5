"""Formation simulation speed with and without delay lines / packet loss.

Prints agent-steps per second (one agent-step = one 2 ms control period of
one quadrotor, leader included) for formations of 3, 10 and 50 followers on a
random spanning-tree digraph, with: no delay; 0.3 s constant delay on every
link (interpolated); 0.3 s delay with 10 % Bernoulli loss.  Ratios are what
to read: all rows run in this one process.

    python benchmarks/bench_formation.py [--followers 3 10 50] [--t-final 1.0]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from uavgames.control.attitude import AttitudePID
from uavgames.control.trajectory import SeedPath
from uavgames.formation.consensus import Formation
from uavgames.formation.law import FormationLaw
from uavgames.formation.links import DelaySpec, LossSpec
from uavgames.graphs import Digraph
from uavgames.models.layout import POS
from uavgames.models.quadrotor import QuadrotorParams
from uavgames.sim.quadsim import SimConfig, simulate_law


def random_tree(n: int, rng: np.random.Generator) -> Digraph:
    A = np.zeros((n, n))
    for k in range(1, n):
        A[k, rng.integers(0, k)] = 1.0
    g = np.zeros(n)
    g[0] = 1.0
    return Digraph(A, g)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--followers", type=int, nargs="+", default=[3, 10, 50])
    ap.add_argument("--t-final", type=float, default=1.0)
    args = ap.parse_args()
    P, pid = QuadrotorParams(), AttitudePID()
    cfg = SimConfig(t_final=args.t_final)
    rng = np.random.default_rng(0)
    cases = {"no delay": (DelaySpec(), LossSpec()),
             "0.3 s delay": (DelaySpec(tau=0.3), LossSpec()),
             "0.3 s + 10% loss": (DelaySpec(tau=0.3), LossSpec(kind="bernoulli", p=0.1))}
    print(f"{'followers':>9} " + " ".join(f"{c:>18}" for c in cases) + "   (agent-steps/s; ratio to no delay)")
    for n in args.followers:
        form = Formation(random_tree(n, rng), rng.normal(scale=2.0, size=(n, 3)) * [1, 1, 0.1])
        x0 = np.zeros((n + 1, 12))
        x0[:, POS] = form.node_offsets + [0, 0, 1.0]
        rates = []
        for delay, loss in cases.values():
            law = FormationLaw(form, SeedPath("circle", ramp_start=0.0, track_start=5.0), P, delay=delay, loss=loss,
                               rng=np.random.default_rng(1))
            t0 = time.perf_counter()
            simulate_law(P, pid, law, x0, cfg)
            rates.append((n + 1) * cfg.n_control / (time.perf_counter() - t0))
        print(f"{n:>9} " + " ".join(f"{r:>11.4g} ({r / rates[0]:.2f})" for r in rates))


if __name__ == "__main__":
    main()
