"""``uavgames reproduce`` rows of kind ``single`` (seed section 2.2, Theorem 1, Figs 9-10)."""

from __future__ import annotations

from typing import Callable

import numpy as np

from uavgames.control.attitude import AttitudePID
from uavgames.control.backstepping import BacksteppingGains, error_matrix, lyapunov_rate_ideal, lyapunov_value
from uavgames.control.trajectory import Hover
from uavgames.core.registry import load_scenario, run_builtin
from uavgames.core.verdict import DIFFERS, Row, verdict
from uavgames.models.layout import N_STATE, POS, VEL
from uavgames.models.quadrotor import QuadrotorParams, rotor_wrench
from uavgames.sim.fast import simulate_fast
from uavgames.sim.quadsim import OffsetReference, SimConfig, simulate
from uavgames.sim.result import ExitReason
from uavgames.single.run import run

__all__ = ["ROWS"]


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
               verdict(ok), equation="(2.33)")


def row_hover() -> Row:
    p = QuadrotorParams()
    mu, tau = rotor_wrench(p, np.full(4, p.omega_hover))
    ok = abs(mu - p.weight) <= 1e-12 * p.weight and np.max(np.abs(tau)) <= 1e-15
    return Row("hover rotor speed (2.17), thrust (2.20)", "Omega_h = sqrt(m g / 4k)",
               f"Omega_h = {p.omega_hover:.2f} rad/s, mu = {mu:.6f} N",
               f"m g = {p.weight:.6f} N, |tau| = {np.max(np.abs(tau)):.1e}", verdict(ok), equation="(2.17), (2.20)")


def _row_tracking(name: str, figure: str) -> Row:
    r = run_builtin(name)
    m = r.metrics
    finished = r.exit_reason is ExitReason.FINISHED
    at_end = m.get("position_error_at_trajectory_end_m", float("nan"))
    final = m["final_position_error_m"]
    shrinking = finished and final < at_end
    ok = finished and shrinking
    return Row(f"{name} ({figure})",
               "tracking error bounded; goes to zero once the path ends (2.5.1)",
               f"max {m['max_position_error_m']:.3f} m, rms {m['rms_position_error_m']:.3f} m, "
               f"at path end {at_end:.4f} m, final {final:.5f} m",
               f"exit {r.exit_reason.value}; hover thrust {m['hover_thrust_N']:.4f} N vs m g "
               f"{m['weight_N']:.4f} N", verdict(ok), equation=f"(2.22), {figure}", scenario=name)


def row_lyapunov() -> Row:
    """Theorem 1 with Assumption 1 taken literally (F = F_d): V of (2.28) must decrease."""
    scn = load_scenario("single-circle", ["sim.inner_loop=ideal", "initial.position=[0.6, -0.4, 0.5]",
                                          "sim.t_final=30", "sim.dt=0.001", "sim.control_dt=0.001"])
    r = run(scn)
    res, b = r.sim, r.built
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
    ok = worst < 0 and res.exit_reason is ExitReason.FINISHED
    return Row("Lyapunov function (2.28) under Assumption 1 (F = F_d)", "V' = -x1'K1x1 - x2~'K2x2~ < 0 (2.32)",
               f"max simulated dV/dt = {worst:.3e} over {int(use.sum())} samples (away from reference "
               "jumps, V > 1e-6 V(0))",
               f"max predicted V' there = {float(np.max(Vdot_pred[:-1][use])):.3e}", verdict(ok),
               equation="(2.28), (2.32)")


def row_step_region() -> Row:
    """Theorem 1 claims global asymptotic stability (under Assumption 1).  Probe
    horizontal set-point steps with the real inner loop and with F = F_d, all
    steps as independent agents of one batched run (stop_on='all')."""
    steps = np.round(np.arange(0.25, 4.01, 0.25), 2)
    x0 = np.zeros((steps.size, N_STATE))
    x0[:, POS] = np.stack([-steps, np.zeros_like(steps), np.ones_like(steps)], axis=1)
    ref = OffsetReference(Hover((0.0, 0.0, 1.0)), np.zeros((steps.size, 3)))
    p, g = QuadrotorParams(), BacksteppingGains()
    out = {}
    # F = F_d runs compiled (sim.fast: the reference's numbers to ~1e-12); the PID loop's large steps fail (f_zd
    # <= 0), and sim.fast answers a failed stop_on="all" run with the numpy reference anyway, so it runs there
    engines = {"pid": simulate, "ideal": simulate_fast}
    for loop in ("pid", "ideal"):
        res = engines[loop](p, g, AttitudePID(), ref, x0, SimConfig(t_final=20.0, inner_loop=loop, stop_on="all"))
        err = np.linalg.norm(res.position_error[-1], axis=-1)
        out[loop] = (res.agent_exit == ExitReason.FINISHED.value) & (err < 1e-2 * steps)
    ok_pid, ok_ideal = out["pid"], out["ideal"]
    largest = float(steps[ok_pid].max()) if ok_pid.any() else 0.0
    first_fail = float(steps[~ok_pid].min()) if (~ok_pid).any() else float("nan")
    return Row("Theorem 1 'globally asymptotically stable': horizontal set-point steps, Table-1 PID inner loop",
               "origin globally asymptotically stable (under Assumption 1)",
               f"converge up to {largest:.2f} m; from {first_fail:.2f} m the run ends with f_zd <= 0 "
               f"(steps {steps.min():.2f}-{steps.max():.2f} m)",
               f"with F = F_d (Assumption 1 exact): {int(ok_ideal.sum())}/{steps.size} steps converge",
               verdict(ok_pid.all(), DIFFERS), equation="Theorem 1")


ROWS: dict[str, Callable[[], Row]] = {
    "error-matrix": row_error_matrix,
    "hover": row_hover,
    "lyapunov-ideal": row_lyapunov,
    "step-region": row_step_region,
    "single-circle": lambda: _row_tracking("single-circle", "Fig. 10"),
    "single-figure8": lambda: _row_tracking("single-figure8", "Fig. 9"),
}
