"""``uavgames reproduce`` rows of kind ``containment`` (seed chapter 5: section 5.4, Remarks 17-18,
Theorems 10-11, (5.12), Figs 28-33)."""

from __future__ import annotations

from functools import lru_cache
from typing import Callable

import numpy as np

from uavgames.containment.analysis import design_summary
from uavgames.containment.certificate import global_loop
from uavgames.containment.simulate import SimSettings, simulate
from uavgames.core.registry import load_scenario, run_builtin
from uavgames.core.verdict import DIFFERS, FAILS, Row, verdict

__all__ = ["ROWS", "SEED_EIGS", "SEED_THRUST", "simulated_l2_gain"]

SCENARIO = "mlf-quadrotor"
#: section 5.4: "The eigenvalues of the pinned Laplacian matrix are 3.000, 0.667, 0.333, 0.333"
SEED_EIGS = (3.000, 0.667, 0.333, 0.333)
#: Figs 30-33: "the total thrust values are converging to mg = 4.5126 N"
SEED_THRUST = 4.5126


@lru_cache(maxsize=None)
def _summary() -> dict:
    return design_summary(load_scenario(SCENARIO).design_domain())


def simulated_l2_gain(d, t_final: float = 200.0, dt: float = 0.01, output: str = "xi") -> tuple[float, float]:
    """The L2 gain measured in a simulation: the LTI followers (5.55) driven from rest by the worst-case
    input of the computed norm (a sinusoid at the peak frequency along the top singular vector of
    ``G(j w_peak)``), ``(int z'z / int w'w)^1/2`` over the last half of the run (cut to whole periods of the
    input), with ``z`` the
    containment errors ``xi / ||C'C||^1/2`` (``output="xi"``) or every follower's cost output
    ``[Q_i^1/2 delta_i; (R_i / (c_i lambda_i))^1/2 u_i]`` built from the simulated states and inputs
    (``output="cost"``).  Returns ``(measured, peak frequency)``."""
    loop = global_loop(d)
    A, Bw = loop.A_cl, loop.B_w
    Cz = loop.C_xi if output == "xi" else loop.C_cost
    w_grid = np.concatenate([[0.0], np.logspace(-3, 2, 2000)])
    best = (0.0, 0.0, None)
    n = A.shape[0]
    for w in w_grid:
        G = Cz @ np.linalg.solve(1j * w * np.eye(n) - A, Bw)
        _, s, Vh = np.linalg.svd(G)
        if s[0] > best[0]:
            best = (float(s[0]), float(w), Vh[0].conj())
    _, w_pk, v = best
    amp, ph = np.abs(v), np.angle(v)
    N = d.graph.n_followers

    def w_ext(t: float) -> np.ndarray:
        return (amp * np.cos(w_pk * t + ph)).reshape(N, -1)

    leaders = np.zeros((d.graph.n_leaders, 3))  # the target is the origin: delta is the state
    tr = simulate(d, leaders, np.zeros((N, 3)),
                  SimSettings(t_final=t_final, dt=dt, control_dt=dt, sample_dt=dt, dynamics="lti", worst_case=False),
                  _params(), w_ext=w_ext)
    # the second half of the run, cut to a whole number of periods of the input: a partial period biases the
    # energy ratio of a sinusoid by up to its share of the window (3.39 / 3.49 / 3.44 for the cost output at
    # 100 / 200 / 400 s over plain halves, against 3.4495 computed; 3.4503 at each with whole periods).  At
    # 200 s the transient is gone: xi's gain is 7.7e-8 from the computed one (1.6e-4 at 100 s)
    window = t_final / 2
    if w_pk > 0.0 and window * w_pk >= 2.0 * np.pi:
        window = np.floor(window * w_pk / (2.0 * np.pi)) * 2.0 * np.pi / w_pk
    half = tr.t >= t_final - window - 1e-9
    if output == "xi":
        z = tr.xi[half] / np.sqrt(np.linalg.norm(d.plant.C.T @ d.plant.C, 2))
        energy = float(np.sum(z**2))
    else:
        energy = 0.0
        for f in d.followers:
            i = f.index
            x, u = tr.state[half, i], tr.u[half, i]
            energy += float(np.einsum("ka,ab,kb->", x, d.Q[i], x) + np.einsum("ka,ab,kb->", u, d.R[i], u) / (f.c * f.lam))
    return float(np.sqrt(energy / np.sum(tr.w[half] ** 2))), w_pk


def _params():
    return load_scenario(SCENARIO).to_domain().params


def row_eigs() -> Row:
    s = _summary()
    ours = s["pinned_laplacian_eigs"]
    ok = np.allclose(sorted(ours), sorted(SEED_EIGS), atol=5e-4)
    return Row("Section 5.4: eigenvalues of the pinned Laplacian sum_j psi_j for the graph (5.56)",
               ", ".join(f"{e:.3f}" for e in SEED_EIGS),
               ", ".join(f"{e:.3f}" for e in ours) + " (per follower lambda_i = h_ii: "
               + ", ".join(f"{e:g}" for e in s["lambdas"]) + ")",
               "eig(L^f + sum_j G_j^b) from the definition psi_j = L^f / M + G_j^b; the seed's list is "
               "eig(L^f / M + sum_j G_j^b), L^f counted once instead of M times (seed-notes C3)",
               verdict(ok, DIFFERS), equation="(5.5), (5.56)", scenario=SCENARIO)


def row_remark17() -> Row:
    f = _summary()["remarks_17_18"]
    sp = f["pinned_laplacian_spectrum"]
    m_ok = all(f["psi_nonsingular_m_matrix"]) and f["pinned_laplacian_nonsingular_m_matrix"] \
        and all(f["psi_inverse_nonnegative"]) and f["pinned_laplacian_inverse_nonnegative"]
    ours = (f"M-matrix facts: {'all hold' if m_ok else 'some fail'}; eigenvalues "
            + ", ".join(f"{e:g} (alg. {a}, geom. {g})" for e, a, g in
                        zip(sp["eigenvalues"], sp["algebraic_multiplicity"], sp["geometric_multiplicity"]))
            + f": diagonalisable = {sp['diagonalisable']}")
    return Row("Remarks 17-18: psi_j and sum_j psi_j nonsingular M-matrices; sum_j psi_j simple (diagonalisable)",
               "Assumption 9 => M-matrices with non-negative inverses, and sum_j psi_j is simple (so Lemma 4's T exists)",
               ours, "eigenvalues, inverses, and n - rank(H - lambda I) per eigenvalue; follower 3 listens to "
               "follower 2 and both have lambda = 1: a Jordan block (seed-notes C2)",
               verdict(m_ok and sp["diagonalisable"]), equation="Remarks 17-18, Lemma 4 (5.15)", scenario=SCENARIO)


def row_sign() -> Row:
    s = _summary()
    ok = s["global_max_real_eig"] < 0 and not s["seed_sign"]["hurwitz"]
    return Row("Sign of the OPFB law: (5.13) u_i = -c_i K_i xi_i against Theorem 11's u = c K xi",
               "(5.13) u_i = -c_i K_i xi_i stabilizes (5.11)",
               f"with (5.13): max Re eig {s['seed_sign']['max_real_eig']:.4g} (unstable); with u_i = +c_i K_i xi_i: "
               f"{s['global_max_real_eig']:.4g} (Hurwitz)",
               "eigenvalues of the closed loop of all followers (5.11) with xi = -(H (x) C) delta (seed-notes C4)",
               DIFFERS if ok else FAILS, equation="(5.13), (5.46), Theorem 11", scenario=SCENARIO)


def row_theorem10() -> Row:
    s = _summary()
    ok = s["theorem10_psd"] and s["theorem10_gap"] < 1e-8
    return Row("Theorem 10: with Qtilde_i (5.41) the graphical-game ARE (5.31) has the local GARE's solution",
               "Ptilde_i = P_i, and Qtilde_i >= 0 for Q_i large enough",
               f"min eig Qtilde_i / ||Q_i|| = {min(s['theorem10_min_eig']):.4g} (PSD); "
               f"max ||Ptilde_i - P_i|| / ||P_i|| = {s['theorem10_gap']:.2g}",
               "(5.31) solved on its own as a CARE in F = A + gamma^-2 D D'P_i (scipy, residual-checked)",
               verdict(ok), equation="Theorem 10, (5.31), (5.41)-(5.45)", scenario=SCENARIO)


def row_theorem11() -> Row:
    """Theorem 11 on the scenario with ``c_1 = 1 / lambda_1`` exactly: the printed ``c_1 = 0.333`` is 1/3
    rounded down, which leaves ``c_1 lambda_1 = 0.999`` just outside (5.47)/(5.50)."""
    printed = _summary()
    s = design_summary(load_scenario(SCENARIO, [f"gains.c=[{1 / 3!r}, 1.5, 3.0, 3.0]"]).design_domain())
    loc = s["local"]
    ok = s["sufficient_condition"] and all(c["max_real_eig"] < 0 and c["max_real_eig_worst_case"] < 0
                                           and c["max_real_eig_worst_case_seed"] < 0 for c in loc) \
        and all(c["l2_gain_cost"] <= s["gamma"] for c in loc)
    return Row("Theorem 11: (5.50) and c_i lambda_i >= 1 => each follower's loop (5.14) stable, with and without "
               "the worst-case disturbance, and L2-gain bounded by gamma (c_1 = 1/3)",
               "B R^-1 B' >= 2 gamma^-2 D D', c_i = 1 / lambda_i (relaxed to >=)",
               f"(5.50) holds: {s['sufficient_condition']}; c_i lambda_i = "
               + ", ".join(f"{v:.3g}" for v in s["c_lambda"]) + "; max Re eig "
               + f"{max(c['max_real_eig'] for c in loc):.4g} / worst case (5.21) "
               + f"{max(c['max_real_eig_worst_case'] for c in loc):.4g} / w = -N xi "
               + f"{max(c['max_real_eig_worst_case_seed'] for c in loc):.4g}; L2 gain w -> cost output "
               + ", ".join(f"{c['l2_gain_cost']:.3f}" for c in loc) + f" (gamma {s['gamma']:g}); with the printed "
               + f"c_1 = 0.333: c_1 lambda_1 = {printed['c_lambda'][0]:.3f}, (5.50) holds: "
               + f"{printed['sufficient_condition']}",
               "eigenvalues and H-infinity norms (slycot ab13dd) of A - c_i lambda_i B K_i C per follower",
               verdict(ok), equation="Theorem 11, (5.47)-(5.50)", scenario=SCENARIO)


def row_l2() -> Row:
    s = _summary()
    d = load_scenario(SCENARIO).design_domain()
    measured, w_pk = simulated_l2_gain(d)
    measured_cost, w_cost = simulated_l2_gain(d, output="cost")
    g, g_cost = s["global_l2_gain"], s["global_l2_gain_cost"]
    wc = s["worst_case"]["l2_gain"]
    ok = g is not None and g <= s["gamma"]
    return Row("(5.12): L2 gain from the disturbances to the containment errors xi bounded by gamma (Definition 5, "
               "Theorem 11)",
               f"int xi'xi / ||C'C|| <= gamma^2 int w'w + beta, gamma = {s['gamma']:g}",
               f"all followers: {g:.4g} (Hamiltonian check {s['global_l2_gain_check']:.4g}; simulated {measured:.4g} at "
               f"{w_pk:.3g} rad/s); with w_1 = -N_1 xi_1 closed: {wc:.4g}; per follower w -> xi: "
               + ", ".join(f"{c['l2_gain_xi']:.3g}" for c in s["local"])
               + "; to the games' cost outputs: per follower "
               + ", ".join(f"{c['l2_gain_cost']:.3g}" for c in s["local"])
               + f", all followers {g_cost:.4g} (simulated {measured_cost:.4g} at {w_cost:.3g} rad/s)",
               "each game bounds its own cost output (Q_i, R_i) by gamma, not xi = -lambda_i C delta (Q = 0.1 on "
               "positions, lambda_1 = 3), and not the group's: the games ignore what reaches a follower through its "
               "neighbours (seed-notes C5)",
               verdict(ok), equation="(5.12), Theorem 11", scenario=SCENARIO)


def row_containment() -> Row:
    r = run_builtin(SCENARIO)
    m = r.metrics
    d0, d1 = np.array(m["initial_hull_distance_m"]), np.array(m["final_hull_distance_m"])
    ok = r.exit_reason.value == "finished" and bool(np.all(d1 <= 1e-3 * max(float(d0.max()), 1e-3)))
    return Row("Lemma 3 / Fig. 28: the followers' outputs converge to the leaders' convex hull (nonlinear quadrotors, "
               "inner PID loop, worst-case disturbance on follower 1)",
               "lim dist(y_i^f, conv(Y_leaders)) = 0 (5.3)",
               f"distance at t = {m['t_end_s']:g} s: " + ", ".join(f"{v:.2e}" for v in d1) + " m (start: "
               + ", ".join(f"{v:.2f}" for v in d0) + f" m); max tilt {m['max_abs_tilt_rad']:.3f} rad",
               "exact distance to the hull by a second-order-cone program per sample (cvxpy + Clarabel); holds when it "
               "fell by 1000x within the run", verdict(ok), equation="Lemma 3, (5.3), Fig. 28", scenario=SCENARIO)


def row_thrust() -> Row:
    r = run_builtin(SCENARIO)
    m = r.metrics
    thrust = np.array(m["final_thrust_N"])
    mg = m["hover_thrust_N"]
    g = r.built.params.g
    ok = abs(SEED_THRUST - mg) <= 5e-5 and np.allclose(thrust, mg, rtol=1e-4)
    return Row("Figs 30-33: total thrust converges to m g",
               f"m g = {SEED_THRUST} N (m = 0.467 kg, g = 9.81 m/s^2)",
               "final thrust " + ", ".join(f"{v:.4f}" for v in thrust) + f" N; m g = {mg:.4f} N; the seed's "
               f"{SEED_THRUST} N is m g for m = {SEED_THRUST / g:.4f} kg",
               "rotor thrust k sum Omega^2 of the simulated quadrotors at the end of the run (seed-notes C6)",
               verdict(bool(ok), DIFFERS), equation="Figs 30-33, (5.55)", scenario=SCENARIO)


ROWS: dict[str, Callable[[], Row]] = {
    "mlf-eigenvalues": row_eigs,
    "mlf-remark17": row_remark17,
    "mlf-sign": row_sign,
    "mlf-theorem10": row_theorem10,
    "mlf-theorem11": row_theorem11,
    "mlf-l2-gain": row_l2,
    "mlf-containment": row_containment,
    "mlf-thrust": row_thrust,
}
