"""The local games, the gains and the global certificate, checked independently.

* GARE (5.22) residual computed here from P; gains (5.48)-(5.49) from their formulas;
* the global closed loop built here by a plain double loop over followers (no kron), compared with
  ``certificate.global_loop``; eigenvalues of the two signs;
* the L2 gain against a frequency sweep and against a simulation driven by the peak-frequency input;
* the cost-output L2 gain <= gamma (what the game guarantees), the xi-output gain above it (C5).
"""

from __future__ import annotations

import numpy as np
import pytest

from uavgames.containment.certificate import global_loop, local_checks, theorem10_gap
from uavgames.containment.game import check_plant, design
from uavgames.containment.graphs import random_graph, seed_graph
from uavgames.containment.rows import simulated_l2_gain
from uavgames.containment.simulate import hover_plant_matrices
from uavgames.errors import DesignConditionError, RankDeficientError

Q = np.diag([0.1, 0.1, 0.1, 5.0, 5.0, 5.0])
R = 10 * np.eye(4)
GAMMA = 3.0


def _plant(C=None):
    A, B = hover_plant_matrices(0.467, 9.81)
    D = np.zeros((6, 1))
    D[5, 0] = 1.0
    return check_plant(A, B, np.eye(6) if C is None else C, D)


def _seed_design(c=(1 / 3, 1.5, 3.0, 3.0)):
    return design(_plant(), seed_graph(), Q, R, GAMMA, c)


def test_gare_and_gains_from_their_formulas():
    d = _seed_design()
    p = d.plant
    for f in d.followers:
        cl = f.c * f.lam
        P = f.P
        res = P @ p.A + p.A.T @ P - cl * P @ p.B @ np.linalg.inv(R) @ p.B.T @ P + Q + P @ p.D @ p.D.T @ P / GAMMA**2
        assert np.abs(res).max() < 1e-9 * np.abs(P).max()
        assert np.all(np.linalg.eigvalsh(P) > 0)
        np.testing.assert_allclose(f.K, np.linalg.inv(R) @ p.B.T @ P @ np.linalg.pinv(p.C), atol=1e-12)
        np.testing.assert_allclose(f.N, p.D.T @ P @ np.linalg.pinv(p.C) / GAMMA**2, atol=1e-12)
        Qt = Q - P @ p.D @ p.D.T @ P / GAMMA**2
        assert np.linalg.eigvalsh(Qt).min() >= 0 and f.theorem10_psd
    assert theorem10_gap(d) < 1e-10


def _loop_by_hand(d, sign):
    """x_i' = A x_i + B u_i, u_i = sign c_i K_i xi_i, xi_i = sum_k a_ik (C x_k - C x_i) - sum_j g_ij C x_i."""
    p, g = d.plant, d.graph
    N, n = g.n_followers, p.n
    Acl = np.zeros((N * n, N * n))
    for i, f in enumerate(d.followers):
        gain = sign * f.c * p.B @ f.K @ p.C
        Acl[i * n:(i + 1) * n, i * n:(i + 1) * n] += p.A
        for k in range(N):
            a = g.follower_adjacency[i, k]
            Acl[i * n:(i + 1) * n, k * n:(k + 1) * n] += a * gain
            Acl[i * n:(i + 1) * n, i * n:(i + 1) * n] -= a * gain
        Acl[i * n:(i + 1) * n, i * n:(i + 1) * n] -= g.leader_pinning[i].sum() * gain
    return Acl


@pytest.mark.parametrize("sign", [+1, -1])
def test_global_loop_equals_a_loop_built_by_hand(sign):
    d = _seed_design()
    loop = global_loop(d, sign=sign)
    np.testing.assert_allclose(loop.A_cl, _loop_by_hand(d, sign), atol=1e-12)
    assert loop.hurwitz == (sign == +1)  # C4: (5.13)'s sign destabilizes, Theorem 11's stabilizes
    # acyclic graph: block-triangular, the eigenvalues are each follower's local loop's
    local = np.concatenate([np.linalg.eigvals(d.plant.A - sign * f.c * f.lam * d.plant.B @ f.K @ d.plant.C)
                            for f in d.followers])
    np.testing.assert_allclose(np.sort_complex(loop.eigenvalues), np.sort_complex(local), atol=1e-6)


def test_l2_gain_against_a_frequency_sweep_and_a_simulation():
    d = _seed_design()
    loop = global_loop(d)
    n = loop.A_cl.shape[0]
    sweep = max(np.linalg.norm(loop.C_xi @ np.linalg.solve(1j * w * np.eye(n) - loop.A_cl, loop.B_w), 2)
                for w in np.concatenate([[0.0], np.logspace(-3, 2, 600)]))
    assert sweep <= loop.l2_gain * (1 + 1e-9)
    assert loop.l2_gain == pytest.approx(sweep, rel=1e-3)
    assert loop.l2_gain == pytest.approx(loop.l2_gain_check, rel=1e-6)
    measured, _ = simulated_l2_gain(d, t_final=200.0, dt=0.02)
    assert measured <= loop.l2_gain * (1 + 1e-3)
    assert measured >= 0.97 * loop.l2_gain


def test_cost_output_gain_is_bounded_by_gamma_but_the_xi_gain_is_not():
    d = _seed_design()
    checks = local_checks(d)
    assert all(c.l2_gain_cost < GAMMA for c in checks)
    assert all(c.max_real_eig < 0 and c.max_real_eig_worst_case < 0 for c in checks)
    assert max(c.l2_gain_xi for c in checks) > GAMMA  # (5.12) as printed does not follow (seed-notes C5)
    loop = global_loop(d)
    assert loop.l2_gain > GAMMA
    # the local bounds do not compose: the group's cost outputs, measured in a simulation too
    assert loop.l2_gain_cost > GAMMA
    measured, _ = simulated_l2_gain(d, t_final=400.0, dt=0.02, output="cost")
    assert 0.97 * loop.l2_gain_cost <= measured <= loop.l2_gain_cost * (1 + 1e-3)


def test_conditions_547_550():
    d = _seed_design()
    assert d.condition_547 and d.condition_550 and d.c_lambda_ok
    printed = _seed_design(c=(0.333, 1.5, 3.0, 3.0))
    assert not printed.c_lambda_ok and not printed.condition_550  # c_1 lambda_1 = 0.999
    p = d.plant
    W = p.B @ np.linalg.inv(R) @ p.B.T
    for f, m in ((1.0, d.margin_547), (2.0, d.margin_550)):
        ref = np.linalg.eigvalsh(W - f * p.D @ p.D.T / GAMMA**2).min() / np.linalg.norm(W, 2)
        np.testing.assert_allclose(m, ref, atol=1e-12)
    # the z-axis entry of B R^-1 B' is 0.1 / m^2 = 0.4585: (5.50) needs 2 / gamma^2 below it
    z = W[5, 5] - 2 * p.D[5, 0] ** 2 / GAMMA**2
    assert z == pytest.approx(0.1 / 0.467**2 - 2 / 9)


@pytest.mark.parametrize("seed", range(4))
def test_random_graphs_global_loop_is_hurwitz(seed):
    rng = np.random.default_rng(seed)
    g = random_graph(int(rng.integers(2, 9)), int(rng.integers(1, 4)), rng)
    d = design(_plant(), g, Q, R, GAMMA, 1.0 / g.node_lambdas())
    loop = global_loop(d)
    np.testing.assert_allclose(loop.A_cl, _loop_by_hand(d, +1), atol=1e-10)
    assert loop.hurwitz and not global_loop(d, sign=-1).hurwitz


def test_theorem10_psd_failure_is_named():
    with pytest.raises(DesignConditionError, match="follower"):
        design(_plant(), seed_graph(), np.diag([0.1, 0.1, 0.1, 5.0, 5.0, 1e-4]), R, GAMMA, (1 / 3, 1, 1, 0.5))


def test_rank_deficient_output_matrix_is_named():
    C = np.eye(6)
    C[5] = C[4]
    with pytest.raises(RankDeficientError, match="rank"):
        _plant(C)


def test_lyapunov_derivatives_of_5_54():
    """V = d'P d: along the undisturbed loop V' = -d'(c l P B R^-1 B'P + Q + gamma^-2 P D D'P) d (no
    condition needed); the seed's printed form -d'(P B R^-1 B'P + Q - gamma^-2 P D D'P) d is V' along the
    worst-case loop (seed-notes C8)."""
    d = _seed_design()
    p = d.plant
    for f in d.followers:
        cl, P = f.c * f.lam, f.P
        S = cl * P @ p.B @ np.linalg.inv(R) @ p.B.T @ P
        W = P @ p.D @ p.D.T @ P / GAMMA**2
        A_u = p.A - cl * p.B @ np.linalg.inv(R) @ p.B.T @ P
        A_w = A_u + p.D @ p.D.T @ P / GAMMA**2
        scale = np.abs(S).max()
        np.testing.assert_allclose(A_u.T @ P + P @ A_u, -(S + Q + W), atol=1e-10 * scale)
        np.testing.assert_allclose(A_w.T @ P + P @ A_w, -(S + Q - W), atol=1e-10 * scale)
        assert np.linalg.eigvalsh(S - W).min() >= -1e-10 * scale  # (5.47) makes the worst-case V' <= -d'Q d


def test_local_worst_case_forms():
    """Theorem 11's w = -N_i xi_i is lambda_i times (5.21): harmless at lambda = 3, unstable at lambda = 5."""
    from uavgames.containment.graphs import ContainmentGraph

    seed = {c.index: c for c in local_checks(_seed_design())}
    assert all(c.max_real_eig_worst_case_seed < 0 for c in seed.values())
    g = ContainmentGraph(np.array([[0, 0, 0, 0], [0, 0, 0, 0], [1, 1, 0, 0], [0, 1, 1, 0]], float),
                         np.array([[1, 2, 1, 1], [2, 1, 1, 0.5], [0, 0, 0, 0], [0, 0, 0, 0]], float))
    d = design(_plant(), g, Q, R, GAMMA, 1.0 / g.node_lambdas())
    checks = local_checks(d)
    assert d.followers[0].lam == 5.0
    assert checks[0].max_real_eig_worst_case < 0 < checks[0].max_real_eig_worst_case_seed
    # the whole group agrees with the local picture
    assert global_loop(d, worst_case=True).max_real_eig > 0 > global_loop(d, worst_case=True, form="game").max_real_eig


def test_theorem10_design_matrices_5_30_and_5_42():
    """R_ik (5.42) > 0, Qhat_ik (5.30) >= 0 and the cost block Q_ik = blkdiag(Qtilde_i, Qhat_ik) >= 0 on every
    edge of the seed's graph (what the proof of Theorem 10 needs), and Qhat_ik by its formula."""
    from uavgames.containment.game import q_block, q_hat

    d = _seed_design()
    p, g = d.plant, d.graph
    N = g.n_followers
    edges = [(i, k) for i in range(N) for k in range(N) if g.follower_adjacency[i, k] > 0]
    assert edges == [(1, 0), (2, 1), (3, 0), (3, 2)]
    for i, k in edges:
        me, nb = d.followers[i], d.followers[k]
        R_ik = me.R_ik(N, p.B, np.eye(4))
        assert np.linalg.eigvalsh(0.5 * (R_ik + R_ik.T)).min() > 0
        Qh = q_hat(g.follower_adjacency[i, k], nb, p.B, R, R_ik)
        ref = nb.P @ p.B @ np.linalg.inv(R) @ R_ik @ np.linalg.inv(R) @ p.B.T @ nb.P
        np.testing.assert_allclose(Qh, ref, atol=1e-12 * np.abs(ref).max())
        assert np.linalg.eigvalsh(0.5 * (Qh + Qh.T)).min() >= -1e-10 * np.abs(Qh).max()
        blk = q_block(me, Qh)
        assert np.linalg.eigvalsh(0.5 * (blk + blk.T)).min() >= -1e-10 * np.abs(blk).max()
