"""Time of the delay analysis (Theorem 3 test, rightmost roots, delay margin) for 3 to 200 agents.

Graphs: a random spanning tree rooted at the leader (each follower i picks its
parent uniformly among the leader and followers 1..i-1), plus N // 3 random
extra edges (which may close cycles); seeded, drawn in the order of --agents
(so 3, 10, 50 give the same graphs as before).  Gains: the seed's
K1 = (2, 2, 3), K2 = (1.5, 1.5, 3).  Two models: the seed's (2.48) with
beta = 1 (A0 = J^c, A1 = J^c) and the per-link model (physical_delay_matrices).

    python benchmarks/bench_delay.py [--agents 3 10 50 100 200] [--tau 0.2] [--seed 0]
                                     [--general-max 50] [--json]

Each quantity is computed by the default structured path (``method='auto'``:
strongly connected components, simultaneous Schur split, closed forms for
commuting pairs) and, for N <= --general-max, by the reference path
(``method='general'``: connected blocks, collocation and frequency sweeps);
the table shows both times and the largest difference between the results
(sup rho absolute, roots matched one to one, relative to 1 + |s|, margin
relative).  With a multi-threaded BLAS on a busy machine,
OPENBLAS_NUM_THREADS=1 is often much faster.  Wall-clock seconds; compare
numbers from one run.
"""

from __future__ import annotations

import argparse
import json
import math
import os

import numpy as np
from scipy.optimize import linear_sum_assignment

from uavgames.control.backstepping import BacksteppingGains
from uavgames.delay import delay_margin, rightmost_roots, sup_rho
from uavgames.formation.matrices import formation_matrix, physical_delay_matrices
from uavgames.graphs import Digraph, random_spanning_digraph
from _timing import timed


def random_graph(n: int, rng: np.random.Generator) -> Digraph:
    return random_spanning_digraph(n, rng)


def roots_diff(a: np.ndarray, b: np.ndarray) -> float:
    """Largest ``|a_i - b_p(i)| / (1 + |a_i|)`` over the best one-to-one matching (inf if the counts differ)."""
    if len(a) != len(b):
        return math.inf
    C = np.abs(a[:, None] - b[None, :]) / (1.0 + np.abs(a[:, None]))
    r, c = linear_sum_assignment(C)
    return float(C[r, c].max()) if len(a) else 0.0


def analyse(A0, A1, kw, tau: float, method: str) -> dict:
    """Times and results of the three quantities by one method (an exception is recorded, not raised)."""
    out: dict = {}
    for name, fn in (("sup_rho", lambda: sup_rho(A0, 1.0, method=method, **kw)),
                     ("roots", lambda: rightmost_roots(A0, A1, tau, count=6, method=method)),
                     ("margin", lambda: delay_margin(A0, A1, method=method))):
        try:
            t, r = timed(fn)
        except Exception as exc:  # noqa: BLE001 - a benchmark reports, it does not stop
            out[name] = {"seconds": None, "error": f"{type(exc).__name__}: {exc}"[:200]}
            continue
        val = {"sup_rho": lambda: r.sup_rho, "roots": lambda: r, "margin": lambda: r.tau}[name]()
        out[name] = {"seconds": t, "value": val}
    return out


def differences(fast: dict, ref: dict) -> dict:
    d: dict = {}
    if "value" in fast["sup_rho"] and "value" in ref["sup_rho"]:
        d["sup_rho"] = abs(fast["sup_rho"]["value"] - ref["sup_rho"]["value"])
    if "value" in fast["roots"] and "value" in ref["roots"]:
        d["roots"] = roots_diff(fast["roots"]["value"], ref["roots"]["value"])
    if "value" in fast["margin"] and "value" in ref["margin"]:
        a, b = fast["margin"]["value"], ref["margin"]["value"]
        d["margin"] = 0.0 if (math.isinf(a) and math.isinf(b)) else abs(a - b) / max(abs(b), 1e-300)
    return d


def _fmt_t(rec: dict) -> str:
    return "   error" if rec.get("seconds") is None else f"{rec['seconds']:8.3f}"


def _jsonable(res: dict) -> dict:
    out = {}
    for k, rec in res.items():
        r = dict(rec)
        if "value" in r:
            v = r["value"]
            if k == "roots":
                r["value"] = [[float(z.real), float(z.imag)] for z in v]
            else:
                r["value"] = None if math.isinf(v) else float(v)
        out[k] = r
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--agents", type=int, nargs="+", default=[3, 10, 50, 100, 200])
    ap.add_argument("--tau", type=float, default=0.2, help="delay for rightmost_roots [s]")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--general-max", type=int, default=50,
                    help="run the reference method='general' only up to this many agents (it is slow)")
    ap.add_argument("--json", action="store_true", help="print one JSON document instead of the table")
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    gains = BacksteppingGains()
    records = []
    if not args.json:
        print(f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS', 'unset')}, tau = {args.tau} s; "
              "seconds fast (method='auto') / general, and the largest difference")
        hdr = (f"{'N':>3} {'model':>9} {'states':>6} | {'sup_rho':>8} {'roots':>8} {'margin':>8} | "
               f"{'gen sup':>8} {'gen root':>8} {'gen marg':>8} | {'d sup':>8} {'d roots':>8} {'d marg':>8} | "
               f"{'sup_rho':>7} {'max Re':>8} {'margin':>8}")
        print(hdr)
        print("-" * len(hdr))
    for n in args.agents:
        d = random_graph(n, rng)
        J = formation_matrix(d, gains)
        A0p, A1p = physical_delay_matrices(d, gains)
        for model, (A0, A1, kw) in {"seed 2.48": (J, J, {}), "link": (A0p, A1p, {"A1": A1p})}.items():
            fast = analyse(A0, A1, kw, args.tau, "auto")
            ref = analyse(A0, A1, kw, args.tau, "general") if n <= args.general_max else None
            diff = differences(fast, ref) if ref is not None else {}
            records.append({"agents": n, "model": model, "states": A0.shape[0], "auto": _jsonable(fast),
                            "general": None if ref is None else _jsonable(ref), "difference": diff})
            if args.json:
                continue
            g = ref or {"sup_rho": {}, "roots": {}, "margin": {}}
            gt = " ".join("       -" if ref is None else _fmt_t(g[k]) for k in ("sup_rho", "roots", "margin"))
            dd = " ".join(f"{diff[k]:8.1e}" if k in diff else "       -" for k in ("sup_rho", "roots", "margin"))
            s = fast["sup_rho"].get("value", math.nan)
            r = fast["roots"].get("value")
            m = fast["margin"].get("value", math.nan)
            re = f"{r[0].real:8.4f}" if r is not None else "   error"
            print(f"{n:>3} {model:>9} {A0.shape[0]:>6} | {_fmt_t(fast['sup_rho'])} {_fmt_t(fast['roots'])} "
                  f"{_fmt_t(fast['margin'])} | {gt} | {dd} | {s:7.4f} {re} {m:8.4f}")
    if args.json:
        print(json.dumps({"tau": args.tau, "seed": args.seed,
                          "openblas_threads": os.environ.get("OPENBLAS_NUM_THREADS"), "runs": records}, indent=1))


if __name__ == "__main__":
    main()
