"""The containment simulator against independent references.

* ``lti``: the sampled-data solution built here from ``expm`` (zero-order hold of ``u`` and the
  worst-case ``w`` over each control period), sample by sample;
* the hover model (5.55) is the linearisation of the chapter-2 quadrotor (finite differences of
  :func:`uavgames.models.quadrotor.dynamics` at hover), so ``u = (theta, phi, psi, mu)`` maps to the
  right Euler angles;
* ``nonlinear`` runs of the CLI with other leaders, graphs and masses end inside the hull with
  thrust ``m g``.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.linalg import expm
from typer.testing import CliRunner

from uavgames.cli import app
from uavgames.containment.hull import hull_distance
from uavgames.containment.run import run
from uavgames.containment.simulate import SimSettings, hover_plant_matrices, simulate
from uavgames.core.registry import load_scenario
from uavgames.models.layout import N_STATE, PHI, THETA, VX, VY, VZ
from uavgames.models.quadrotor import QuadrotorParams, dynamics
from uavgames.sim.guard import StopFlag
from uavgames.sim.result import ExitReason

runner = CliRunner()


def test_hover_model_is_the_linearisation_of_the_chapter2_quadrotor():
    par = QuadrotorParams()
    _, B = hover_plant_matrices(par.mass, par.g)
    x0 = np.zeros(N_STATE)
    mu0, tau = par.weight, np.zeros(3)
    h = 1e-6

    def acc(dphi=0.0, dtheta=0.0, dmu=0.0):
        x = x0.copy()
        x[PHI], x[THETA] = dphi, dtheta
        d = dynamics(x, np.array(mu0 + dmu), tau, par)
        return np.array([d[VX], d[VY], d[VZ]])

    J = np.column_stack([(acc(dtheta=h) - acc(dtheta=-h)) / (2 * h), (acc(dphi=h) - acc(dphi=-h)) / (2 * h),
                         np.zeros(3), (acc(dmu=h) - acc(dmu=-h)) / (2 * h)])
    np.testing.assert_allclose(J, B[3:], atol=1e-6)


def _sampled_data_reference(d, leaders, followers, T, n_steps, form):
    """x_{k+1} = Phi x_k + Gam (u_k, w_k) for all followers, with u, w computed from x_k."""
    p, g = d.plant, d.graph
    N, n, m, pw = g.n_followers, p.n, p.B.shape[1], p.D.shape[1]
    E = np.zeros((n + m + pw, n + m + pw))
    E[:n, :n], E[:n, n:n + m], E[:n, n + m:] = p.A, p.B, p.D
    F = expm(E * T)
    Phi, Gu, Gw = F[:n, :n], F[:n, n:n + m], F[:n, n + m:]
    yl = np.hstack([leaders, np.zeros_like(leaders)]) @ p.C.T
    x = np.hstack([followers, np.zeros_like(followers)])
    out = [x.copy()]
    for _ in range(n_steps):
        y = x @ p.C.T
        xi = g.follower_adjacency @ y - g.follower_adjacency.sum(1)[:, None] * y \
            + g.leader_pinning @ yl - g.leader_pinning.sum(1)[:, None] * y
        u = np.stack([f.c * f.K @ xi[i] for i, f in enumerate(d.followers)])
        w = np.zeros((N, pw))
        for i in g.well_informed:
            if form == "seed":
                w[i] = -d.followers[i].N @ xi[i]
            elif form == "game":  # (5.21) on the distance from the Lemma-3 target (the leaders' centroid here)
                target = np.r_[leaders.mean(axis=0), np.zeros(3)]
                w[i] = p.D.T @ d.followers[i].P @ (x[i] - target) / d.gamma**2
        x = x @ Phi.T + u @ Gu.T + w @ Gw.T
        out.append(x.copy())
    return np.array(out)


@pytest.mark.parametrize("form", ["seed", "game", None])
def test_lti_simulation_matches_the_sampled_data_solution(form):
    b = load_scenario("mlf-quadrotor").to_domain()
    cfg = SimSettings(t_final=3.0, dt=0.002, control_dt=0.01, sample_dt=0.01, dynamics="lti",
                      worst_case=form is not None, worst_case_form=form or "seed")
    tr = simulate(b.design, b.leaders, b.followers, cfg, b.params)
    ref = _sampled_data_reference(b.design, b.leaders, b.followers, 0.01, cfg.n_control, form)
    np.testing.assert_allclose(tr.state, ref, atol=1e-9)
    assert tr.exit_reason is ExitReason.FINISHED
    if form is not None:
        assert np.abs(tr.w[:, 0]).max() > 0 and np.all(tr.w[:, 1:] == 0)  # only follower 1 is well-informed
    else:
        assert np.all(tr.w == 0)


def test_nonlinear_run_keeps_the_set_points_and_yaw():
    b = load_scenario("mlf-quadrotor", ["sim.t_final=4", "sim.yaw=0.3"]).to_domain()
    tr = simulate(b.design, b.leaders, b.followers, b.sim, b.params)
    assert np.abs(tr.euler_des[..., :2]).max() <= b.sim.tilt_limit + 1e-15
    assert np.abs(tr.euler_des[..., :2]).max() == pytest.approx(b.sim.tilt_limit)  # the limit is reached
    np.testing.assert_array_equal(tr.euler_des[..., 2], 0.3)  # B's psi column is zero: u_psi = 0
    np.testing.assert_array_equal(tr.u[..., 2], 0.0)


def test_stop_flag_interrupts_with_what_ran_kept():
    b = load_scenario("mlf-quadrotor", ["sim.t_final=2", "sim.dynamics=lti"]).to_domain()
    stop = StopFlag()
    calls = []

    def progress(f):
        calls.append(f)
        if f > 0.3:
            stop.set("a test")

    tr = simulate(b.design, b.leaders, b.followers, b.sim, b.params, stop=stop, progress=progress)
    assert tr.exit_reason is ExitReason.INTERRUPTED and 0.3 < tr.t_end < 2.0
    assert np.all(np.isfinite(tr.state)) and tr.t[-1] == tr.t_end


TETRA = [[0, 0, 0.5], [3, 0, 0.5], [0, 3, 0.5], [1, 1, 3]]


def _metrics(*sets):
    """The run's metrics and exit reason without its log and figures (the CLI path, which writes them, is
    ``_run``)."""
    res = run(load_scenario("mlf-quadrotor", list(sets)))
    return dict(res.metrics), res.exit_reason


def _run(tmp_path, *sets):
    args = ["run", "mlf-quadrotor", "--json", "--out", str(tmp_path)]
    for s in sets:
        args += ["--set", s]
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.stdout
    return json.loads(res.stdout)["metrics"]


SOLID = [f"leaders.positions={TETRA}", "graph.follower_adjacency=[[0,0,0,0],[0,0,0,0],[1,1,0,0],[0,1,1,0]]",
         "graph.leader_pinning=[[1,2,1,1],[2,1,1,0.5],[0,0,0,0],[0,0,0,0]]", "gains.c=null", "plant.mass=0.5"]


def test_followers_end_inside_a_solid_hull_with_thrust_m_g():
    """Four leaders spanning a tetrahedron, two well-informed followers with unequal pinning weights
    (lambda = 5 and 4.5), a heavier vehicle, the local game's worst case (5.21): the Lemma-3 target
    is inside the hull and the thrust settles at the new m g."""
    m, _ = _metrics(*SOLID, "disturbance.form=game", "sim.t_final=60")
    assert m["global_max_real_eig_worst_case"] < 0
    assert np.all(np.array(m["final_hull_distance_m"]) < 1e-9)  # inside: exactly zero up to the solver
    np.testing.assert_allclose(m["final_thrust_N"], 0.5 * 9.81, rtol=1e-4)
    assert m["hover_thrust_N"] == pytest.approx(0.5 * 9.81)
    assert m["max_abs_tilt_rad"] < np.pi / 6 + 0.05


def test_seed_worst_case_form_destabilizes_a_strongly_pinned_follower():
    """w_i = -N_i xi_i is lambda_i times (5.21): with lambda_1 = 5 the loop has an unstable eigenvalue,
    and the simulation (which knows nothing of the certificate) diverges (seed-notes C7)."""
    m, exit_reason = _metrics(*SOLID, "sim.dynamics=lti", "sim.t_final=30")
    assert m["global_max_real_eig_worst_case"] > 0 and m["global_max_real_eig"] < 0
    assert exit_reason is ExitReason.DIVERGED


@pytest.mark.parametrize("yaw", [0.0, 1.5])
def test_followers_reach_the_seed_hull(yaw):
    """Also at a heading far from the linearisation's psi = 0: the inputs are rotated into the heading."""
    m, _ = _metrics("sim.t_final=60", f"sim.yaw={yaw}")
    d0, d1 = np.array(m["initial_hull_distance_m"]), np.array(m["final_hull_distance_m"])
    assert np.all(d1 < 1e-3 * d0.max())
    L = load_scenario("mlf-quadrotor").to_domain().leaders
    np.testing.assert_allclose(d1, hull_distance(np.array(m["final_positions_m"]), L), atol=1e-7)
    np.testing.assert_allclose(m["final_positions_m"], np.tile(L.mean(axis=0), (4, 1)), atol=2e-3)  # the centroid


def test_mcap_log_holds_every_agent_and_the_summary(tmp_path):
    from mcap.reader import make_reader

    _run(tmp_path, "sim.t_final=3", "sim.dynamics=lti")
    with open(tmp_path / "mlf-quadrotor.mcap", "rb") as f:
        msgs = [(ch.topic, m.log_time, json.loads(m.data)) for _, ch, m in make_reader(f).iter_messages()]
    topics = {t for t, _, _ in msgs}
    assert {f"/follower{i}/{k}" for i in range(1, 5) for k in ("pose", "attitude", "containment")} \
        | {f"/leader{j}/pose" for j in range(1, 4)} | {"/run/summary"} == topics
    poses = [(ns, d) for t, ns, d in msgs if t == "/follower1/pose"]
    assert len(poses) == 151  # 3 s at 50 Hz, both ends
    late = [(ns, d) for ns, d in poses if ns >= 1_500_000_000]
    ns, d = late[0]
    assert d["timestamp"]["sec"] == ns // 10**9 and d["timestamp"]["nsec"] == ns % 10**9 < 10**9
    summary = next(d for t, _, d in msgs if t == "/run/summary")
    assert summary["scenario"] == "mlf-quadrotor" and len(summary["metrics"]["final_positions_m"]) == 4
