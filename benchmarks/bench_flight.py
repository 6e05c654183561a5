"""Timing of the flight stack's 500 Hz master loop: p50 / p99 tick period and compute time for formations
of 3 and 10 vehicles (leader + a directed chain of followers), flown in real time (time scale 1) on this
machine, every vehicle a separate process.

    python benchmarks/bench_flight.py [--vehicles 3 10] [--path-s 12] [--time-scale 1] [--json]

Times are in milliseconds of flight time (equal to wall time at time scale 1).  The compute time is the
master's work in one tick (receive, state machines, controllers, set points, log); the period is the
time between tick starts (2 ms when the loop keeps up; ticks the loop was too late for are skipped and
counted).  Nothing here is asserted.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from _timing import timed

from uavgames.core.jsonio import dumps
from uavgames.core.registry import load_scenario
from uavgames.flight.master import FlyOptions, fly


def chain_overrides(n_vehicles: int, path_s: float) -> list[str]:
    """formation-directed with ``n_vehicles - 1`` followers in a chain, 1.5 m apart along x."""
    n = n_vehicles - 1
    A = [[1 if j == i - 1 else 0 for j in range(n)] for i in range(n)]
    pin = [1] + [0] * (n - 1)
    offsets = [c for i in range(n) for c in (1.5 * (i + 1), 0.0, 0.0)]
    return [f"graph.adjacency={A}", f"graph.pinning={pin}", f"offsets={offsets}", f"sim.t_final={path_s}"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicles", type=int, nargs="+", default=[3, 10])
    ap.add_argument("--path-s", type=float, default=12.0, help="path length after take-off [s] (TRACK_PATH from 10 s)")
    ap.add_argument("--time-scale", type=float, default=1.0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    rows = []
    for n in args.vehicles:
        scn = load_scenario("formation-directed", chain_overrides(n, args.path_s))
        with tempfile.TemporaryDirectory() as tmp:
            wall, rep = timed(lambda: fly(scn, FlyOptions(time_scale=args.time_scale, out_dir=Path(tmp))))
        d = rep.to_dict()
        rms = [v["formation_rms_error_m"] for v in d["vehicles"][1:]]
        rows.append({"vehicles": n, "wall_s": wall, "exit_reason": d["exit_reason"], **d["tick"],
                     "final_states": sorted({v["final_state"] for v in d["vehicles"]}),
                     "max_formation_rms_m": max(rms) if rms else None})
    if args.json:
        print(dumps({"flight_tick": rows}))
        return 0
    print(f"{'vehicles':>8} {'wall s':>7} {'ticks':>7} {'skipped':>7} {'period p50':>10} {'p99':>7} "
          f"{'compute p50':>11} {'p99':>7}  exit")
    for r in rows:
        print(f"{r['vehicles']:>8} {r['wall_s']:>7.1f} {r['ticks']:>7} {r['skipped']:>7} {r['period_p50_ms']:>10.3f} "
              f"{r['period_p99_ms']:>7.3f} {r['compute_p50_ms']:>11.3f} {r['compute_p99_ms']:>7.3f}  "
              f"{r['exit_reason']} {r['final_states']}")
    print(f"(ms of flight time; time scale {args.time_scale:g}; a 500 Hz loop has a 2 ms budget)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
