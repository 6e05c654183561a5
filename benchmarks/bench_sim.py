"""Agent-steps per second of the batched simulator vs the per-agent reference.

One agent-step = one control period (2 ms, one RK4 step at dt = 2 ms) of one
quadrotor with the full cascade (backstepping, inversion, PID, rotor wrench).
Both paths run the same inputs in the same process; the ratio is what to
read (absolute numbers drift on shared machines).

    python benchmarks/bench_sim.py [--agents 1 100 1000] [--t-final 0.4]
"""

from __future__ import annotations

import argparse

import numpy as np

from uavgames.control.attitude import AttitudePID
from uavgames.control.backstepping import BacksteppingGains
from uavgames.control.trajectory import SeedPath
from uavgames.models.layout import POS
from uavgames.models.quadrotor import QuadrotorParams
from uavgames.sim.quadsim import OffsetReference, SimConfig, simulate, simulate_per_agent
from _timing import timed


def setup(n: int, rng: np.random.Generator):
    x0 = np.zeros((n, 12))
    x0[:, POS] = rng.normal(scale=0.05, size=(n, 3)) + [0, 0, 1.0]
    offsets = rng.normal(scale=0.5, size=(n, 3)) * [1, 1, 0.1]
    ref = OffsetReference(SeedPath(shape="circle", ramp_start=0.0, track_start=5.0), offsets)
    return x0, ref



def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--agents", type=int, nargs="+", default=[1, 100, 1000])
    ap.add_argument("--t-final", type=float, default=0.4, help="simulated seconds per run")
    args = ap.parse_args()
    p, g, pid = QuadrotorParams(), BacksteppingGains(), AttitudePID()
    cfg = SimConfig(t_final=args.t_final, dt=0.002, control_dt=0.002)
    rng = np.random.default_rng(0)
    print(f"{'agents':>7} {'batched agent-steps/s':>22} {'reference agent-steps/s':>24} {'ratio':>7} {'max |diff|':>11}")
    for n in args.agents:
        x0, ref = setup(n, rng)
        tb, rb = timed(lambda: simulate(p, g, pid, ref, x0, cfg))
        tr, rr = timed(lambda: simulate_per_agent(p, g, pid, ref, x0, cfg))
        steps = n * cfg.n_control
        diff = float(np.max(np.abs(rb.states - rr.states)))
        print(f"{n:>7} {steps / tb:>22.4g} {steps / tr:>24.4g} {tr / tb:>7.1f} {diff:>11.1e}")


if __name__ == "__main__":
    main()
