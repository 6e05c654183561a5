"""Time of the delay analysis (Theorem 3 test, rightmost roots, delay margin) for 3, 10 and 50 agents.

Graphs: a random spanning tree rooted at the leader (each follower i picks its
parent uniformly among the leader and followers 1..i-1), plus N // 3 random
extra edges (which may close cycles); seeded.  Gains: the seed's K1 = (2, 2, 3),
K2 = (1.5, 1.5, 3).  Two models: the seed's (2.48) with beta = 1
(A0 = J^c, A1 = J^c) and the per-link model (physical_delay_matrices).

    python benchmarks/bench_delay.py [--agents 3 10 50] [--tau 0.2] [--seed 0]

The matrices are small to medium (the axes decouple, so the blocks are 2N x 2N);
with a multi-threaded BLAS on a busy machine, OPENBLAS_NUM_THREADS=1 is often
much faster.  Wall-clock seconds are printed; compare numbers from one run.
"""

from __future__ import annotations

import argparse
import os

import numpy as np

from uavgames.control.backstepping import BacksteppingGains
from uavgames.delay import delay_margin, rightmost_roots, sup_rho
from uavgames.formation.matrices import formation_matrix, physical_delay_matrices
from uavgames.graphs import Digraph
from _timing import timed


def random_graph(n: int, rng: np.random.Generator) -> Digraph:
    A = np.zeros((n, n))
    g = np.zeros(n)
    for i in range(n):
        p = int(rng.integers(-1, i)) if i > 0 else -1
        if p < 0:
            g[i] = 1.0
        else:
            A[i, p] = 1.0
    for _ in range(n // 3):
        i, j = rng.choice(n, size=2, replace=False)
        A[i, j] = 1.0
    return Digraph(A, g).require_spanning_tree()



def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--agents", type=int, nargs="+", default=[3, 10, 50])
    ap.add_argument("--tau", type=float, default=0.2, help="delay for rightmost_roots [s]")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    gains = BacksteppingGains()
    print(f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset')}, tau = {args.tau} s")
    hdr = f"{'N':>3} {'model':>9} {'states':>6} | {'sup_rho s':>9} {'roots s':>8} {'margin s':>8} | " \
          f"{'sup_rho':>8} {'max Re(tau)':>11} {'margin [s]':>10}"
    print(hdr)
    print("-" * len(hdr))
    for n in args.agents:
        d = random_graph(n, rng)
        J = formation_matrix(d, gains)
        A0p, A1p = physical_delay_matrices(d, gains)
        for model, (A0, A1, kw) in {"seed 2.48": (J, J, {}), "link": (A0p, A1p, {"A1": A1p})}.items():
            t_s, s = timed(lambda: sup_rho(A0, 1.0, **kw))
            t_r, r = timed(lambda: rightmost_roots(A0, A1, args.tau, count=6))
            t_m, m = timed(lambda: delay_margin(A0, A1))
            marg = "inf" if np.isinf(m.tau) else f"{m.tau:.4f}"
            print(f"{n:>3} {model:>9} {A0.shape[0]:>6} | {t_s:9.3f} {t_r:8.3f} {t_m:8.3f} | "
                  f"{s.sup_rho:8.4f} {r[0].real:11.4f} {marg:>10}")


if __name__ == "__main__":
    main()
