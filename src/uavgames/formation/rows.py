"""``uavgames reproduce`` rows of kind ``formation`` (seed sections 2.3-2.5, Theorems 2-4, Figs 6-8, 12-15)."""

from __future__ import annotations

from typing import Callable

import numpy as np

from uavgames.control.backstepping import BacksteppingGains
from uavgames.core.registry import load_scenario, run_builtin
from uavgames.core.verdict import DIFFERS, FAILS, HOLDS, Row, verdict
from uavgames.delay import delay_margin, lmi_corrected, lmi_seed
from uavgames.formation.analysis import analyze_formation
from uavgames.formation.matrices import formation_matrix, theorem2
from uavgames.formation.run import seed_form_run
from uavgames.graphs import Digraph
from uavgames.models.layout import POS
from uavgames.sim.result import ExitReason

__all__ = ["ROWS"]

#: the seed's graphs (2.58) undirected, (2.59) directed chain, (2.60) two followers
SEED_GRAPHS = {"2.58": ([[0, 1, 0], [1, 0, 1], [0, 1, 0]], [1, 0, 0]),
               "2.59": ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [1, 0, 0]),
               "2.60": ([[0, 0], [1, 0]], [1, 0])}


def _row_formation(name: str, figure: str) -> Row:
    r = run_builtin(name)
    m = r.metrics
    tol = 0.01 * float(np.min(np.linalg.norm(r.built.formation.offsets, axis=1)))
    ok = r.exit_reason is ExitReason.FINISHED and m["worst_final_formation_error_m"] < tol
    rms = ", ".join(f"{v:.3f}" for v in m["rms_formation_error_m"])
    return Row(f"{name} ({figure})", "followers keep the formation (offsets Delta_i) behind the leader",
               f"rms formation error per follower [{rms}] m, worst final {m['worst_final_formation_error_m']:.4f} m",
               f"exit {r.exit_reason.value}; final < 1% of the smallest offset ({tol:.3f} m)",
               verdict(ok), equation=f"(2.43), {figure}", scenario=name)


def row_fig6_vs_fig7() -> Row:
    """Seed 2.4.3.2: 'Fig. 7 is the same as Fig. 6 since the graph ... contains a spanning tree'."""
    und, dire = run_builtin("formation-undirected"), run_builtin("formation-directed")
    gap = float(np.max(np.linalg.norm(und.sim.states[:, 1:, POS] - dire.sim.states[:, 1:, POS], axis=-1)))
    return Row("Fig. 7 (directed 2.59) vs Fig. 6 (undirected 2.58)", "'Fig. 7 is the same as Fig. 6'",
               f"largest distance between the same follower in the two runs: {gap:.3f} m",
               f"worst rms formation error: undirected {und.metrics['worst_rms_formation_error_m']:.3f} m, "
               f"directed {dire.metrics['worst_rms_formation_error_m']:.3f} m",
               verdict(gap < 0.01, DIFFERS), equation="(2.58), (2.59), Figs 6-7")


def row_theorem2() -> Row:
    g = BacksteppingGains()
    res = {k: theorem2(Digraph(A, p), g) for k, (A, p) in SEED_GRAPHS.items()}
    ok = all(r.hurwitz and r.lg_nonsingular_m_matrix for r in res.values())
    ours = ", ".join(f"({k}) max Re eig J^c = {r.max_real_eig:.3f}" for k, r in res.items())
    return Row("Theorem 2 on the seed's graphs", "L+G nonsingular M-matrix => J^c (2.46) Hurwitz", ours,
               "L+G nonsingular M-matrix (Z-matrix, eigenvalues in the open RHP): " + ", ".join(
                   f"{k}: {r.lg_nonsingular_m_matrix}" for k, r in res.items()), verdict(ok),
               equation="Theorem 2, (2.46)")


def row_theorem3() -> Row:
    """Theorem 3 on the seed's own delay experiment (2.59, tau = 2 s, beta = 1)."""
    scn = load_scenario("formation-directed-delay")
    a = analyze_formation(scn, "seed")
    dde = seed_form_run(scn, scn.to_domain())
    nrm = np.linalg.norm(dde.x, axis=1)
    margin = "none" if a["delay_margin_s"] is None else f"{a['delay_margin_s']:.3f} s"
    holds = a["delay_independent"]  # the claim is stability for every delay
    return Row("Theorem 3: (2.48) with (2.59), beta = 1, tau = 2 s (section 2.4.3.3, Fig. 8)",
               "stable independent of delay for beta in (-1, 1]",
               f"sup_w rho = {a['sup_rho']:.4f} ({'>' if a['sup_rho'] > 1 else '<='} 1), largest certified beta = "
               f"{a['beta_max_delay_independent']:.4f}; delay margin {margin}; rightmost root at tau = 2 s: "
               f"{a['rightmost_roots'][0][0]:+.4f} {a['rightmost_roots'][0][1]:+.4f}j",
               f"time-domain (2.48) from the scenario's initial error: |x| {nrm[0]:.2f} -> {nrm[-1]:.3g} in "
               f"{dde.t[-1]:.0f} s", verdict(holds), equation="Theorem 3, (2.48)")


def row_fig8_physical() -> Row:
    """The 2 s delay with the physical link model (own state undelayed) on the quadrotors."""
    a = analyze_formation(load_scenario("formation-directed-delay"), "physical")
    r = run_builtin("formation-directed-delay")
    m = r.metrics
    ok = r.exit_reason is ExitReason.FINISHED and a["stable_at_tau"] and m["worst_final_formation_error_m"] < 0.01
    margin = "none (delay-independent)" if a["delay_margin_s"] is None else f"{a['delay_margin_s']:.3f} s"
    return Row("Fig. 8 with physical links: (2.59), every received state 2 s late",
               "formation stable with a 2 s delay",
               f"delay margin {margin}; rightmost root {a['rightmost_roots'][0][0]:+.4f} "
               f"{a['rightmost_roots'][0][1]:+.4f}j",
               f"quadrotor run ({r.exit_reason.value}): worst rms formation error "
               f"{m['worst_rms_formation_error_m']:.3f} m, final {m['worst_final_formation_error_m']:.2e} m",
               verdict(ok), equation="(2.59), Fig. 8", scenario="formation-directed-delay")


def row_theorem4() -> Row:
    """Theorem 4's LMI (2.57) as printed, against the exact distributed-delay margin
    and a corrected (Jensen) Lyapunov-Krasovskii LMI."""
    J = formation_matrix(Digraph(*SEED_GRAPHS["2.59"]), BacksteppingGains())
    r = lmi_seed(J, beta=1.0)
    corr = lmi_corrected(J, J, 0.5)
    m = delay_margin(J, J, distributed=True)
    return Row("Theorem 4 LMI (2.57) for (2.52) with (2.59), beta = 1", "LMI feasible => (2.52) asymptotically stable",
               f"LMI (2.57) feasible: {r.feasible} (clarabel '{r.status}'); its block [[bS, PJ], [J'P, -bS]] has "
               "bS > 0 on the diagonal, so it can never be negative definite",
               f"exact distributed-delay margin {m.tau:.3f} s; corrected LK LMI at tau = 0.5 s: "
               f"feasible {corr.feasible} ('{corr.status}')",
               HOLDS if r.feasible else FAILS, equation="Theorem 4, (2.52), (2.57)")


def row_packet_loss() -> Row:
    """Section 2.4.1: the links 'tolerate up to 10% packet loss'."""
    lossy, clean = run_builtin("formation-directed-loss"), run_builtin("formation-directed")
    lm, cm = lossy.metrics, clean.metrics
    ok = lossy.exit_reason is ExitReason.FINISHED and lm["worst_final_formation_error_m"] < 0.01
    rate = 1.0 - float(lossy.built.law.delivered[1:].mean())
    return Row("formation-directed-loss: (2.59), 100 Hz packets, 10 % Bernoulli loss (section 2.4.1)",
               "the UDP links tolerate up to 10 % packet loss",
               f"worst rms formation error {lm['worst_rms_formation_error_m']:.3f} m, final "
               f"{lm['worst_final_formation_error_m']:.2e} m (loss drawn: {100 * rate:.1f} %)",
               f"same run without loss or packetisation: rms {cm['worst_rms_formation_error_m']:.3f} m",
               verdict(ok), equation="section 2.4.1", scenario="formation-directed-loss")


ROWS: dict[str, Callable[[], Row]] = {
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
