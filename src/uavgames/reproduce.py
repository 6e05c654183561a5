"""Rows of ``uavgames reproduce``: each seed claim, our number, an independent
check, and a verdict that comes from the computation (never from the seed).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from functools import lru_cache
from typing import Callable

import numpy as np

from uavgames.control.backstepping import BacksteppingGains, error_matrix, lyapunov_rate_ideal, lyapunov_value
from uavgames.io.scenario import load_scenario
from uavgames.models.layout import VEL
from uavgames.models.quadrotor import QuadrotorParams, rotor_wrench
from uavgames.pipeline import simulate_scenario

HOLDS, FAILS, DIFFERS = "holds", "fails", "differs"


@lru_cache(maxsize=None)
def _run_builtin(name: str):
    """One simulation per built-in scenario per process (rows share runs)."""
    return simulate_scenario(load_scenario(name))


@dataclass
class Row:
    experiment: str
    seed: str
    ours: str
    check: str
    verdict: str

    def as_dict(self) -> dict:
        return asdict(self)


def row_error_matrix() -> Row:
    gains = BacksteppingGains()
    eig = np.linalg.eigvals(error_matrix(gains))
    # independent: per-axis characteristic polynomial s^2 + (k1+k2) s + (1 + k1 k2)
    roots = np.concatenate([np.roots([1.0, kd, kp]) for kd, kp in zip(gains.kd, gains.kp)])
    same = np.allclose(np.sort_complex(eig), np.sort_complex(roots), atol=1e-10)
    ok = same and np.max(eig.real) < 0
    return Row("error dynamics J (2.33), K1=diag(2,2,3), K2=diag(1.5,1.5,3)", "J is Hurwitz",
               f"max Re(eig J) = {np.max(eig.real):.4f}",
               f"roots of s^2+(k1+k2)s+(1+k1k2) per axis {'match' if same else 'DIFFER'}",
               HOLDS if ok else FAILS)


def row_hover() -> Row:
    p = QuadrotorParams()
    mu, tau = rotor_wrench(p, np.full(4, p.omega_hover))
    ok = abs(mu - p.weight) <= 1e-12 * p.weight and np.max(np.abs(tau)) <= 1e-15
    return Row("hover rotor speed (2.17), thrust (2.20)", "Omega_h = sqrt(m g / 4k)",
               f"Omega_h = {p.omega_hover:.2f} rad/s, mu = {mu:.6f} N",
               f"m g = {p.weight:.6f} N, |tau| = {np.max(np.abs(tau)):.1e}", HOLDS if ok else FAILS)


def _row_tracking(name: str, figure: str) -> Row:
    res, _ = _run_builtin(name)
    m = res.metrics
    finished = res.exit_reason.value == "finished"
    at_end = m.get("position_error_at_trajectory_end_m", float("nan"))
    final = m["final_position_error_m"]
    shrinking = finished and final < at_end
    ok = finished and shrinking
    return Row(f"{name} ({figure})",
               "tracking error bounded; goes to zero once the path ends (2.5.1)",
               f"max {m['max_position_error_m']:.3f} m, rms {m['rms_position_error_m']:.3f} m, "
               f"at path end {at_end:.4f} m, final {final:.5f} m",
               f"exit {res.exit_reason.value}; hover thrust {m['hover_thrust_N']:.4f} N vs m g "
               f"{m['weight_N']:.4f} N", HOLDS if ok else FAILS)


def row_lyapunov() -> Row:
    """Theorem 1 with Assumption 1 taken literally (F = F_d): V of (2.28) must decrease."""
    scn = load_scenario("single-circle", ["sim.inner_loop=ideal", "initial.position=[0.6, -0.4, 0.5]",
                                          "sim.t_final=30", "sim.dt=0.001", "sim.control_dt=0.001"])
    res, b = simulate_scenario(scn)
    e_p = res.position_error[:, 0]
    e_v = res.vel_ref[:, 0] - res.states[:, 0, VEL]
    V = lyapunov_value(e_p, e_v, b.gains)
    Vdot_pred = lyapunov_rate_ideal(e_p, e_v, b.gains)
    # ignore samples where the reference velocity jumps (10 s, 15 s, path end): V is not differentiable there
    t = res.t
    jumps = np.array([10.0, 15.0, b.trajectory.t_end])
    smooth = np.min(np.abs(t[:-1, None] - jumps[None, :]), axis=1) > 2 * res.control_dt
    live = V[:-1] > 1e-6 * V[0]  # below that dV is floating-point round-off
    use = smooth & live
    dV = np.diff(V) / np.diff(t)
    worst = float(np.max(dV[use]))
    ok = worst < 0 and res.exit_reason.value == "finished"
    return Row("Lyapunov function (2.28) under Assumption 1 (F = F_d)", "V' = -x1'K1x1 - x2~'K2x2~ < 0 (2.32)",
               f"max simulated dV/dt = {worst:.3e} over {int(use.sum())} samples (away from reference "
               "jumps, V > 1e-6 V(0))",
               f"max predicted V' there = {float(np.max(Vdot_pred[:-1][use])):.3e}", HOLDS if ok else FAILS)


def row_step_region() -> Row:
    """Theorem 1 claims global asymptotic stability (under Assumption 1).  Probe
    horizontal set-point steps with the real inner loop and with F = F_d, all
    steps as independent agents of one batched run (stop_on='all')."""
    from uavgames.control.attitude import AttitudePID
    from uavgames.control.trajectory import Hover
    from uavgames.sim.quadsim import OffsetReference, SimConfig, simulate

    steps = np.round(np.arange(0.25, 4.01, 0.25), 2)
    from uavgames.models.layout import N_STATE, POS

    x0 = np.zeros((steps.size, N_STATE))
    x0[:, POS] = np.stack([-steps, np.zeros_like(steps), np.ones_like(steps)], axis=1)
    ref = OffsetReference(Hover((0.0, 0.0, 1.0)), np.zeros((steps.size, 3)))
    p, g = QuadrotorParams(), BacksteppingGains()
    out = {}
    for loop in ("pid", "ideal"):
        res = simulate(p, g, AttitudePID(), ref, x0, SimConfig(t_final=20.0, inner_loop=loop, stop_on="all"))
        err = np.linalg.norm(res.position_error[-1], axis=-1)
        out[loop] = (res.agent_exit == "finished") & (err < 1e-2 * steps)
    ok_pid, ok_ideal = out["pid"], out["ideal"]
    largest = float(steps[ok_pid].max()) if ok_pid.any() else 0.0
    first_fail = float(steps[~ok_pid].min()) if (~ok_pid).any() else float("nan")
    verdict = HOLDS if ok_pid.all() else DIFFERS
    return Row("Theorem 1 'globally asymptotically stable': horizontal set-point steps, Table-1 PID inner loop",
               "origin globally asymptotically stable (under Assumption 1)",
               f"converge up to {largest:.2f} m; from {first_fail:.2f} m the run ends with f_zd <= 0 "
               f"(steps {steps.min():.2f}-{steps.max():.2f} m)",
               f"with F = F_d (Assumption 1 exact): {int(ok_ideal.sum())}/{steps.size} steps converge",
               verdict)


def _row_formation(name: str, figure: str) -> Row:
    res, b = _run_builtin(name)
    m = res.metrics
    tol = 0.01 * float(np.min(np.linalg.norm(b.formation.offsets, axis=1)))
    ok = res.exit_reason.value == "finished" and m["worst_final_formation_error_m"] < tol
    rms = ", ".join(f"{v:.3f}" for v in m["rms_formation_error_m"])
    return Row(f"{name} ({figure})", "followers keep the formation (offsets Delta_i) behind the leader",
               f"rms formation error per follower [{rms}] m, worst final {m['worst_final_formation_error_m']:.4f} m",
               f"exit {res.exit_reason.value}; final < 1% of the smallest offset ({tol:.3f} m)",
               HOLDS if ok else FAILS)


def row_fig6_vs_fig7() -> Row:
    """Seed 2.4.3.2: 'Fig. 7 is the same as Fig. 6 since the graph ... contains a spanning tree'."""
    from uavgames.models.layout import POS

    und, _ = _run_builtin("formation-undirected")
    dire, _ = _run_builtin("formation-directed")
    gap = float(np.max(np.linalg.norm(und.states[:, 1:, POS] - dire.states[:, 1:, POS], axis=-1)))
    same = gap < 0.01
    return Row("Fig. 7 (directed 2.59) vs Fig. 6 (undirected 2.58)", "'Fig. 7 is the same as Fig. 6'",
               f"largest distance between the same follower in the two runs: {gap:.3f} m",
               f"worst rms formation error: undirected {und.metrics['worst_rms_formation_error_m']:.3f} m, "
               f"directed {dire.metrics['worst_rms_formation_error_m']:.3f} m",
               HOLDS if same else DIFFERS)


def row_theorem2() -> Row:
    from uavgames.analysis.delay import theorem2
    from uavgames.graphs import Digraph

    g = BacksteppingGains()
    cases = {"2.58": ([[0, 1, 0], [1, 0, 1], [0, 1, 0]], [1, 0, 0]), "2.59": ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [1, 0, 0]),
             "2.60": ([[0, 0], [1, 0]], [1, 0])}
    res = {k: theorem2(Digraph(A, p), g) for k, (A, p) in cases.items()}
    ok = all(r.hurwitz and r.lg_nonsingular_m_matrix for r in res.values())
    ours = ", ".join(f"({k}) max Re eig J^c = {r.max_real_eig:.3f}" for k, r in res.items())
    return Row("Theorem 2 on the seed's graphs", "L+G nonsingular M-matrix => J^c (2.46) Hurwitz", ours,
               "L+G nonsingular M-matrix (Z-matrix, eigenvalues in the open RHP): " + ", ".join(
                   f"{k}: {r.lg_nonsingular_m_matrix}"
                                                             for k, r in res.items()), HOLDS if ok else FAILS)


def row_theorem3() -> Row:
    """Theorem 3 on the seed's own delay experiment (2.59, tau = 2 s, beta = 1)."""
    from uavgames.analyze import analyze_formation
    from uavgames.pipeline import seed_form_run

    from uavgames.pipeline import build_formation

    scn = load_scenario("formation-directed-delay")
    a = analyze_formation(scn, "seed")
    dde = seed_form_run(scn, build_formation(scn))
    nrm = np.linalg.norm(dde.x, axis=1)
    margin = "none" if a["delay_margin_s"] is None else f"{a['delay_margin_s']:.3f} s"
    holds = a["delay_independent"]  # the claim is stability for every delay
    return Row("Theorem 3: (2.48) with (2.59), beta = 1, tau = 2 s (section 2.4.3.3, Fig. 8)",
               "stable independent of delay for beta in (-1, 1]",
               f"sup_w rho = {a['sup_rho']:.4f} ({'>' if a['sup_rho'] > 1 else '<='} 1), largest certified beta = {a['beta_max_delay_independent']:.4f}; "
               f"delay margin {margin}; rightmost root at tau = 2 s: "
               f"{a['rightmost_roots'][0][0]:+.4f} {a['rightmost_roots'][0][1]:+.4f}j",
               f"time-domain (2.48) from the scenario's initial error: |x| {nrm[0]:.2f} -> {nrm[-1]:.3g} in "
               f"{dde.t[-1]:.0f} s", HOLDS if holds else FAILS)


def row_fig8_physical() -> Row:
    """The 2 s delay with the physical link model (own state undelayed) on the quadrotors."""
    from uavgames.analyze import analyze_formation

    a = analyze_formation(load_scenario("formation-directed-delay"), "physical")
    res, _ = _run_builtin("formation-directed-delay")
    m = res.metrics
    ok = res.exit_reason.value == "finished" and a["stable_at_tau"] and m["worst_final_formation_error_m"] < 0.01
    margin = "none (delay-independent)" if a["delay_margin_s"] is None else f"{a['delay_margin_s']:.3f} s"
    return Row("Fig. 8 with physical links: (2.59), every received state 2 s late",
               "formation stable with a 2 s delay",
               f"delay margin {margin}; rightmost root {a['rightmost_roots'][0][0]:+.4f} "
               f"{a['rightmost_roots'][0][1]:+.4f}j",
               f"quadrotor run ({res.exit_reason.value}): worst rms formation error "
               f"{m['worst_rms_formation_error_m']:.3f} m, final {m['worst_final_formation_error_m']:.2e} m",
               HOLDS if ok else FAILS)


def row_theorem4() -> Row:
    """Theorem 4's LMI (2.57) as printed, against the exact distributed-delay margin
    and a corrected (Jensen) Lyapunov-Krasovskii LMI."""
    from uavgames.analysis.delay import delay_margin, formation_matrix, lmi_corrected, lmi_seed
    from uavgames.graphs import Digraph

    J = formation_matrix(Digraph([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [1, 0, 0]), BacksteppingGains())
    r = lmi_seed(J, beta=1.0)
    corr = lmi_corrected(J, J, 0.5)
    m = delay_margin(J, J, distributed=True)
    return Row("Theorem 4 LMI (2.57) for (2.52) with (2.59), beta = 1", "LMI feasible => (2.52) asymptotically stable",
               f"LMI (2.57) feasible: {r.feasible} (clarabel '{r.status}'); its block [[bS, PJ], [J'P, -bS]] has "
               "bS > 0 on the diagonal, so it can never be negative definite",
               f"exact distributed-delay margin {m.tau:.3f} s; corrected LK LMI at tau = 0.5 s: "
               f"feasible {corr.feasible} ('{corr.status}')",
               FAILS if not r.feasible else HOLDS)


def row_packet_loss() -> Row:
    """Section 2.4.1: the links 'tolerate up to 10% packet loss'."""
    lossy, b = _run_builtin("formation-directed-loss")
    clean, _ = _run_builtin("formation-directed")
    lm, cm = lossy.metrics, clean.metrics
    ok = lossy.exit_reason.value == "finished" and lm["worst_final_formation_error_m"] < 0.01
    rate = 1.0 - float(b.law.delivered[1:].mean())
    return Row("formation-directed-loss: (2.59), 100 Hz packets, 10 % Bernoulli loss (section 2.4.1)",
               "the UDP links tolerate up to 10 % packet loss",
               f"worst rms formation error {lm['worst_rms_formation_error_m']:.3f} m, final "
               f"{lm['worst_final_formation_error_m']:.2e} m (loss drawn: {100 * rate:.1f} %)",
               f"same run without loss or packetisation: rms {cm['worst_rms_formation_error_m']:.3f} m",
               HOLDS if ok else FAILS)


EXPERIMENTS: dict[str, Callable[[], Row]] = {
    "error-matrix": row_error_matrix,
    "hover": row_hover,
    "lyapunov-ideal": row_lyapunov,
    "step-region": row_step_region,
    "single-circle": lambda: _row_tracking("single-circle", "Fig. 10"),
    "single-figure8": lambda: _row_tracking("single-figure8", "Fig. 9"),
    "formation-undirected": lambda: _row_formation("formation-undirected", "Fig. 6"),
    "formation-directed": lambda: _row_formation("formation-directed", "Fig. 7"),
    "fig6-vs-fig7": row_fig6_vs_fig7,
    "formation-2uav-circle": lambda: _row_formation("formation-2uav-circle", "Figs 13, 15"),
    "formation-2uav-figure8": lambda: _row_formation("formation-2uav-figure8", "Figs 12, 14"),
    "packet-loss": row_packet_loss,
    "theorem2": row_theorem2,
    "theorem3-delay": row_theorem3,
    "fig8-physical": row_fig8_physical,
    "theorem4-lmi": row_theorem4,
}


def _register_chapter4() -> None:
    from uavgames.hinf.reproduce_rows import EXPERIMENTS as CH4

    for key, fn in CH4.items():
        EXPERIMENTS[key] = (lambda fn=fn: Row(**fn()))


_register_chapter4()


def run_rows(only: list[str] | None = None, progress=None) -> list[Row]:
    """Run the named experiments (all by default); ``progress(fraction)`` after each row."""
    names = list(EXPERIMENTS) if not only else only
    unknown = [n for n in names if n not in EXPERIMENTS]
    if unknown:
        raise KeyError(f"unknown experiment(s) {unknown}; choose from {list(EXPERIMENTS)}")
    rows = []
    for i, n in enumerate(names):
        rows.append(EXPERIMENTS[n]())
        if progress is not None:
            progress((i + 1) / len(names))
    return rows
