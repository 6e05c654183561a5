"""Agent-steps per second of the compiled fast path (uavgames.sim.fast) vs the numpy batched simulate().

One agent-step = one control period (2 ms, one RK4 step at dt = 2 ms) of one quadrotor with the full
cascade (backstepping, inversion, PID, rotor wrench).  Both paths run the same inputs in the same
process, each the best of ``--repeat`` runs; the fast path is warmed up first, so its numbers exclude
the numba compile, which is printed separately (the first call in a process loads the kernel from
numba's cache or compiles it; ``--fresh-compile`` also times a compile from an empty cache in a
subprocess).  Numbers are printed, never asserted; the ratio is what to read (absolute numbers drift
on shared machines).

    python benchmarks/bench_fast.py [--agents 1 100 1000 10000] [--t-final 0.4] [--repeat 3] [--json]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile

import numba
import numpy as np
from _timing import timed

from uavgames.control.attitude import AttitudePID
from uavgames.control.backstepping import BacksteppingGains
from uavgames.control.trajectory import SeedPath
from uavgames.core.jsonio import dumps
from uavgames.models.layout import POS
from uavgames.models.quadrotor import QuadrotorParams
from uavgames.sim.fast import compile_kernel, simulate_fast
from uavgames.sim.quadsim import OffsetReference, SimConfig, simulate


def setup(n: int, rng: np.random.Generator):
    """n agents 5 cm (rms) off their own offset reference: no agent fails, so the fast path never falls back."""
    offsets = rng.normal(scale=0.5, size=(n, 3)) * [1, 1, 0.1]
    x0 = np.zeros((n, 12))
    x0[:, POS] = offsets + rng.normal(scale=0.05, size=(n, 3)) + [0, 0, 1.0]
    ref = OffsetReference(SeedPath(shape="circle", ramp_start=0.0, track_start=1.0), offsets)
    return x0, ref


def best(fn, repeat: int):
    """Shortest of ``repeat`` timed runs and the last result."""
    runs = [timed(fn) for _ in range(repeat)]
    return min(t for t, _ in runs), runs[-1][1]


def fresh_compile_seconds() -> float:
    """Seconds of a compile from an empty numba cache (in a subprocess, so this process's cache is untouched)."""
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        code = "from uavgames.sim.fast import compile_kernel; print(compile_kernel())"
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    return float(out.stdout.split()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--agents", type=int, nargs="+", default=[1, 100, 1000])
    ap.add_argument("--t-final", type=float, default=0.4, help="simulated seconds per run")
    ap.add_argument("--repeat", type=int, default=5, help="runs per path and size; the best is kept")
    ap.add_argument("--fresh-compile", action="store_true", help="also time a compile from an empty cache")
    ap.add_argument("--json", action="store_true", help="print strict JSON instead of the table")
    args = ap.parse_args()
    first_call = compile_kernel()  # warm-up: cache load or compile, excluded from the timings below
    fresh = fresh_compile_seconds() if args.fresh_compile else None
    p, g, pid = QuadrotorParams(), BacksteppingGains(), AttitudePID()
    cfg = SimConfig(t_final=args.t_final, dt=0.002, control_dt=0.002, stop_on="all")
    rng = np.random.default_rng(0)
    rows = []
    for n in args.agents:
        x0, ref = setup(n, rng)
        tf, rf = best(lambda ref=ref, x0=x0: simulate_fast(p, g, pid, ref, x0, cfg), args.repeat)
        tr, rr = best(lambda ref=ref, x0=x0: simulate(p, g, pid, ref, x0, cfg), args.repeat)
        steps = n * cfg.n_control
        rows.append({"agents": n, "fast_agent_steps_per_s": steps / tf, "numpy_agent_steps_per_s": steps / tr,
                     "ratio": tr / tf, "max_abs_diff_states": float(np.max(np.abs(rf.states - rr.states))),
                     "fast_s": tf, "numpy_s": tr, "exit_reason": rr.exit_reason.value})
    meta = {"first_call_s": first_call, "fresh_compile_s": fresh, "threads": numba.get_num_threads(),
            "threading_layer": numba.threading_layer(), "t_final": args.t_final, "control_steps": cfg.n_control,
            "repeat": args.repeat}
    if args.json:
        print(dumps({"meta": meta, "rows": rows}, indent=2))
        return
    print(f"first fast call in this process (cache load or compile): {first_call:.2f} s"
          + (f"; compile from an empty cache: {fresh:.2f} s" if fresh is not None else ""))
    print(f"numba threads: {meta['threads']} ({meta['threading_layer']}); {cfg.n_control} control steps per run, "
          f"best of {args.repeat}")
    print(f"{'agents':>7} {'fast agent-steps/s':>19} {'numpy agent-steps/s':>20} {'ratio':>7} {'max |diff|':>11} "
          f"{'exit':>9}")
    for r in rows:  # an exit other than 'finished' means the fast path fell back to the reference
        print(f"{r['agents']:>7} {r['fast_agent_steps_per_s']:>19.4g} {r['numpy_agent_steps_per_s']:>20.4g} "
              f"{r['ratio']:>7.1f} {r['max_abs_diff_states']:>11.1e} {r['exit_reason']:>9}")


if __name__ == "__main__":
    main()
