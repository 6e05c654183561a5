"""Chapter-4 designs: speed of ``nash`` against a bare SciPy ARE, and the data cost of Algorithms 3-4.

* ``nash`` (verified GARE + independent Hamiltonian solve + certificate with an
  H-infinity norm) vs ``scipy.linalg.solve_continuous_are`` on the stacked
  game form with no checks, and ``solve_gare`` alone; medians of ``--repeat`` interleaved runs,
  printed as ratios (absolute times drift on shared machines).
* Algorithms 3 and 4 on the F-16 and a random plant: data groups used against
  the minimum n(n+1)/2 + np + nm of Remark 15, iterations, wall time (data
  collection and learning separately) and the error against the model-based gain.

    python benchmarks/bench_hinf.py [--repeat 20]
"""

from __future__ import annotations

import os

# Small dense matrices: threaded BLAS only adds contention (20x slower ARE solves on a loaded 2-core box).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import scipy.linalg as sla  # noqa: E402

from uavgames.hinf.designs import nash  # noqa: E402
from uavgames.hinf.gamma_star import gamma_star_gare  # noqa: E402
from uavgames.hinf.learning import alg3, alg4, collect_data, min_data_groups  # noqa: E402
from uavgames.hinf.plant import f16_lateral, make_plant  # noqa: E402
from uavgames.linalg import observability_matrix, solve_gare  # noqa: E402
from uavgames.models import f16_lateral as f16m  # noqa: E402


def random_plant(seed: int, n: int = 6, m: int = 2, p: int = 2, q: int = 3):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n)) / np.sqrt(n)
    B = rng.standard_normal((n, m))
    D = rng.standard_normal((n, p))
    C = rng.standard_normal((q, n))
    _, hi = gamma_star_gare(A, B, np.eye(n), np.eye(m), D, rtol=1e-8)
    return make_plant(A, B, C, D, np.eye(n), np.eye(m), 1.5 * hi, F0=solve_gare(A, B, np.eye(n), np.eye(m)).K,
                      name=f"random-{seed} (n={n})")


def bench_are(pl, repeat: int) -> None:
    Baug = np.hstack([pl.B, pl.D])
    Raug = sla.block_diag(pl.R, -pl.gamma**2 * np.eye(pl.p))
    nash(pl)  # warm (imports python-control)
    fns = {
        "bare": lambda: sla.solve_continuous_are(pl.A, Baug, pl.Q, Raug),
        "gare": lambda: solve_gare(pl.A, pl.B, pl.Q, pl.R, pl.D, pl.gamma),
        "nash": lambda: nash(pl),
    }
    times = {k: [] for k in fns}
    for _ in range(repeat):  # interleaved, so that machine load hits all three alike
        for k, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            times[k].append(time.perf_counter() - t0)
    t = {k: float(np.median(v)) for k, v in times.items()}
    print(f"{pl.name}: bare scipy ARE {t['bare'] * 1e3:.2f} ms | solve_gare (verified) {t['gare'] * 1e3:.2f} ms "
          f"= {t['gare'] / t['bare']:.1f}x | nash (GARE + Hamiltonian check + certificate) {t['nash'] * 1e3:.2f} ms "
          f"= {t['nash'] / t['bare']:.1f}x  (medians of {repeat})")


def bench_alg3(pl, factor: int = 2) -> None:
    s_min = min_data_groups(pl.n, pl.m, pl.p)
    ref = solve_gare(pl.A, pl.B, pl.Q, pl.R, pl.D, pl.gamma)
    for s1 in (s_min + max(2, s_min // 10), factor * s_min):
        rng = np.random.default_rng(0)
        t0 = time.perf_counter()
        data = collect_data(pl, pl.F0, None, 0.1, s1, rng)
        t1 = time.perf_counter()
        res = alg3(data, pl.Q, pl.R, pl.gamma, pl.F0, pl.C)
        t2 = time.perf_counter()
        err = np.linalg.norm(res.F - ref.K) / np.linalg.norm(ref.K)
        print(f"  alg3 {pl.name}: {s1} groups (minimum {s_min}, {s1 / s_min:.2f}x), {res.iterations} iterations, "
              f"collect {t1 - t0:.3f} s, learn {t2 - t1:.3f} s, ||F - F_nash||/||F_nash|| = {err:.1e}, "
              f"cond(Phi) = {res.ls_condition:.1e}")


def bench_alg4(pl, k: float, K0) -> None:
    pl4 = pl.with_(Q=k * pl.C.T @ pl.C)
    s_min = min_data_groups(pl.n, pl.m, pl.p)
    Kstar = solve_gare(pl.A, pl.B, pl4.Q, pl.R, pl.D, pl.gamma).K
    for s1 in (s_min + max(2, s_min // 10), 2 * s_min):
        rng = np.random.default_rng(0)
        t0 = time.perf_counter()
        data = collect_data(pl4, K0 @ pl.C, None, 0.1, s1, rng, measure="output")
        t1 = time.perf_counter()
        res = alg4(data, pl.R, pl.gamma, k, K0, pl.n)
        t2 = time.perf_counter()
        O = observability_matrix(pl.A, pl.C)[: res.n_blocks * pl.q]
        err = np.linalg.norm(res.F @ O - Kstar, 2)
        print(f"  alg4 {pl.name}: {s1} groups (minimum {s_min}, {s1 / s_min:.2f}x), nu = {res.n_blocks} blocks, "
              f"{res.iterations} iterations, collect {t1 - t0:.3f} s, learn {t2 - t1:.3f} s, "
              f"||F~O - K*||_2 = {err:.1e} (seed: {f16m.ALG4_ERROR_SEED})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=20)
    args = ap.parse_args()
    f16 = f16_lateral()
    rnd = random_plant(0)
    print("nash vs bare SciPy ARE")
    for pl in (f16, rnd):
        bench_are(pl, args.repeat)
    print("Algorithm 3 (state data); minimum groups n(n+1)/2 + np + nm (Remark 15)")
    for pl in (f16, rnd):
        bench_alg3(pl)
    print("Algorithm 4 (output data)")
    bench_alg4(f16, f16m.K_ALG4, f16m.K0_SEED)


if __name__ == "__main__":
    main()
