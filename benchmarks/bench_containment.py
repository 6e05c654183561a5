"""Containment game (seed chapter 5): design, certificate, simulation and hull-distance timings.

For N followers and M = 3 leaders (N = 4: the seed graph (5.56); otherwise
``random_graph(N, 3)``), plant (5.55) at hover with C = I6, D = e6, gains
Q = diag(0.1, 0.1, 0.1, 5, 5, 5), R = 10 I4, gamma = 3, c_i = 1 / lambda_i:

* design: graph + ``check_plant`` + ``game.design`` (N GAREs), median of ``--repeats``;
* certificate: ``certificate.global_loop`` once (eigenvalues and the L2 gain of the
  6N-state group loop, by slycot and by Hamiltonian bisection);
* simulation: ``simulate.simulate`` with ``nonlinear`` and ``lti`` dynamics, in
  follower-steps per second (one follower-step = one 2 ms control period of one
  follower, two RK4 steps at the default dt = 1 ms) and wall time; leaders and follower
  starts are random;
* hull distance: ``hull.HullDistance(leaders, N)`` construction + first solve (cvxpy
  compiles the problem at its first solve, so ``construct_s`` alone is small), then the
  median of ``--repeats`` further solves (on the final positions of the lti run).

Ratios are what to read: every row runs in this one process (absolute numbers drift
on shared machines).  No timing is asserted.

The simulation runs with ``worst_case=False`` unless ``--worst-case`` is given.  The
seed's ``w_i = -N_i xi_i`` on the well-informed followers is ``lambda_i`` times the
game's worst case ``gamma^-2 D'P_i delta_i`` (``xi_i = -lambda_i C delta_i``); it is
harmless for the seed graph (lambda = 3) but, with the random graphs' weights,
well-informed followers with lambda_i above about 4-5 are unstable under it
(N = 40: max Re eig of ``global_loop(worst_case=True)`` = +2.40) and the runs diverge,
which would cut them short.  A run that stops early is reported with its reason and
its rate is counted over the steps it made.

The certificate is skipped above ``--max-cert-followers`` (default 40), decided by
measurement on the 2-core development machine: N = 4 about 0.1 s; N = 40 (240
states) 22-55 s; N = 100 (600 states) 340 s (slycot ``linfnorm`` 6 s, the
Hamiltonian bisection 135 s, and ``eigvals`` of A_cl 0.2 s, recomputed by each of
the three steps).  N = 400 (2400 states) was measured piecewise: ``eigvals`` of A_cl
36 s, one 4800 x 4800 Hamiltonian eigenvalue test 100 s (the bisection needs about 30
of them) and one of the 2801 complex 2400 x 2400 frequency-grid solves 1.7 s, so
over an hour for the bisection; slycot's ``linfnorm`` alone did not finish in 600 s
(two tries).

    python benchmarks/bench_containment.py [--followers 4 40 400] [--json]
        [--max-cert-followers 40] [--repeats 3] [--t-final T] [--worst-case]
"""

from __future__ import annotations

import argparse
import statistics
import warnings

import numpy as np
from _timing import timed

from uavgames.containment import certificate, game, graphs, hull, simulate
from uavgames.core.jsonio import dumps
from uavgames.models.quadrotor import QuadrotorParams

M_LEADERS = 3
Q = np.diag([0.1, 0.1, 0.1, 5.0, 5.0, 5.0])
R = 10.0 * np.eye(4)
GAMMA = 3.0


def default_t_final(n: int) -> float:
    """Simulated seconds per run, so that each case takes about one to a few seconds here."""
    return 10.0 if n <= 10 else 5.0 if n <= 100 else 2.0


def build(n: int, seed: int) -> game.ContainmentDesign:
    """Graph, plant check and the N local games: what the design time measures."""
    graph = graphs.seed_graph() if n == 4 else graphs.random_graph(n, M_LEADERS, np.random.default_rng(seed))
    A, B = simulate.hover_plant_matrices(0.467, 9.81)
    D = np.zeros((6, 1))
    D[5, 0] = 1.0
    plant = game.check_plant(A, B, np.eye(6), D)
    return game.design(plant, graph, Q, R, GAMMA, c=1.0 / graph.node_lambdas())


def median_time(fn, repeats: int) -> tuple[float, object]:
    runs = [timed(fn) for _ in range(repeats)]
    return statistics.median(t for t, _ in runs), runs[-1][1]


def bench(n: int, args: argparse.Namespace) -> dict:
    row: dict = {"followers": n, "leaders": M_LEADERS, "states": 6 * n}
    t_design, d = median_time(lambda: build(n, args.seed), args.repeats)
    row["design_s"] = t_design

    if n <= args.max_cert_followers:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t_cert, gl = timed(lambda: certificate.global_loop(d))
        row["certificate"] = {"seconds": t_cert, "hurwitz": gl.hurwitz, "max_real_eig": gl.max_real_eig,
                              "l2_gain": gl.l2_gain, "l2_gain_check": gl.l2_gain_check}
    else:
        row["certificate"] = {"seconds": None, "skipped": f"N = {n} > --max-cert-followers = "
                              f"{args.max_cert_followers} (6N = {6 * n} states; see the module doc)"}

    rng = np.random.default_rng(args.seed + 1)
    leaders = rng.uniform([-2.0, -2.0, 1.0], [2.0, 2.0, 3.0], size=(M_LEADERS, 3))
    starts = rng.uniform([-4.0, -4.0, 0.5], [4.0, 4.0, 3.5], size=(n, 3))
    T = args.t_final if args.t_final is not None else default_t_final(n)
    params = QuadrotorParams()
    sims, last = {}, None
    for dyn in ("nonlinear", "lti"):
        cfg = simulate.SimSettings(t_final=T, dynamics=dyn, worst_case=args.worst_case)
        t_sim, tr = timed(lambda cfg=cfg: simulate.simulate(d, leaders, starts, cfg, params))
        # a run that diverges stops early: count the control steps it made (to the last stored sample)
        steps = cfg.n_control if tr.exit_reason.value == "finished" else round(tr.t_end / cfg.control_dt)
        sims[dyn] = {"t_final": T, "t_end": tr.t_end, "control_steps": steps, "seconds": t_sim,
                     "follower_steps_per_s": n * steps / t_sim, "exit": tr.exit_reason.value,
                     "message": tr.message}
        last = tr
    row["simulation"] = sims

    t_first, hd = timed(lambda: hull.HullDistance(leaders, n))
    t_first1, _ = timed(lambda: hd(starts))
    end = last.positions[-1]
    t_rep, dist = median_time(lambda: hd(end), args.repeats)
    row["hull"] = {"first_s": t_first + t_first1, "construct_s": t_first, "repeat_s": t_rep,
                   "max_final_distance": float(np.max(dist))}
    return row


def _fmt(x: float | None, spec: str = ".3g") -> str:
    return "-" if x is None else format(x, spec)


def print_table(rows: list[dict]) -> None:
    print(f"{'N':>4} {'design s':>9} {'cert s':>8} {'cert/des':>8}  "
          f"{'T s':>4} {'nonlin f-steps/s':>16} {'(wall s)':>8} {'lti f-steps/s':>14} {'(wall s)':>8} "
          f"{'lti/nonlin':>10}  {'hull 1st s':>10} {'hull rep s':>10} {'1st/rep':>7}")
    for r in rows:
        c, s, h = r["certificate"], r["simulation"], r["hull"]
        nl, li = s["nonlinear"], s["lti"]
        ratio = None if c["seconds"] is None else c["seconds"] / r["design_s"]
        print(f"{r['followers']:>4} {_fmt(r['design_s']):>9} {_fmt(c['seconds']):>8} {_fmt(ratio, '.0f'):>8}  "
              f"{nl['t_final']:>4g} {nl['follower_steps_per_s']:>16.4g} {nl['seconds']:>8.3g} "
              f"{li['follower_steps_per_s']:>14.4g} {li['seconds']:>8.3g} "
              f"{li['follower_steps_per_s'] / nl['follower_steps_per_s']:>10.1f}  "
              f"{h['first_s']:>10.3g} {h['repeat_s']:>10.3g} {h['first_s'] / h['repeat_s']:>7.1f}")
    for r in rows:
        c = r["certificate"]
        if "skipped" in c:
            print(f"N = {r['followers']}: certificate skipped: {c['skipped']}")
        else:
            print(f"N = {r['followers']}: certificate hurwitz = {c['hurwitz']}, max Re eig = {c['max_real_eig']:.4g}, "
                  f"L2 gain = {c['l2_gain']:.6g} (bisection {c['l2_gain_check']:.6g})")
        bad = [f"{k}: {v['message']}" for k, v in r["simulation"].items() if v["exit"] != "finished"]
        if bad:
            print(f"N = {r['followers']}: simulation stopped early, rates over the steps made ({', '.join(bad)})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--followers", type=int, nargs="+", default=[4, 40, 400])
    ap.add_argument("--max-cert-followers", type=int, default=40,
                    help="skip certificate.global_loop above this N (measured cost: module doc)")
    ap.add_argument("--repeats", type=int, default=3, help="repeats of the design and of the hull re-solve")
    ap.add_argument("--t-final", type=float, default=None,
                    help="simulated seconds per run (default: 10 s for N <= 10, 5 s for N <= 100, else 2 s)")
    ap.add_argument("--worst-case", action="store_true",
                    help="close the seed's w_i = -N_i xi_i on the well-informed followers (SimSettings' default; "
                         "off here: it makes the random graphs diverge, see the module doc)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", action="store_true", help="print one strict JSON object instead of the table")
    args = ap.parse_args()
    rows = [bench(n, args) for n in args.followers]
    if args.json:
        print(dumps({"benchmark": "containment", "leaders": M_LEADERS, "repeats": args.repeats,
                     "worst_case": args.worst_case, "max_cert_followers": args.max_cert_followers, "rows": rows}))
    else:
        print_table(rows)


if __name__ == "__main__":
    main()
