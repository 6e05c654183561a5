"""Rigid-body players (seed 3.1-3.8, 3.47-3.59): conventions, the corrected (3.57), the two attitude routes,
the exact Nash-velocity derivatives, the torque law, conservation, RK4 order, tracking and capture on pe-5-4."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.polynomial import chebyshev as C
from pursuit_cases import PE_5_4, PE_10_9, params

from uavgames.core.registry import load_scenario
from uavgames.errors import BudgetError, GameError, ParameterError, ShapeError, SingularAttitudeError
from uavgames.models.rotations import euler_to_quat, quat_to_rotation
from uavgames.pursuit import ExactValue, GameExit, simulate_kinematic
from uavgames.pursuit.attitude import (
    AttitudeGains,
    J_matrix,
    ThrustChart,
    attitude_torque,
    body_rates_358,
    desired_attitude,
    euler_attitude,
    euler_route_quaternion,
    force_direction,
    quat_rate,
    quat_rotate,
    seed_force_direction_357,
    seed_roll_357,
    seed_torque_359,
)
from uavgames.pursuit.jet import nash_velocity_jet, nash_velocity_rate
from uavgames.pursuit.rigid import (
    EVADER,
    N_STATE,
    OMEGA,
    POS,
    PURSUER,
    QUAT,
    VEL,
    RigidBody,
    RigidLoop,
    rigid_derivative,
    simulate_rigid,
)
from uavgames.sim.integrate import rk4_step

RNG = np.random.default_rng(11)
E1 = np.array([1.0, 0.0, 0.0])


def _unit(a):
    return a / np.linalg.norm(a, axis=-1, keepdims=True)


def _random_quats(n):
    return _unit(RNG.normal(size=(n, 4)))


def _seed_S(a):
    """The seed's S(a) printed under (3.55): S(a) b = b x a."""
    S = np.zeros(a.shape[:-1] + (3, 3))
    S[..., 0, 1], S[..., 0, 2], S[..., 1, 2] = a[..., 2], -a[..., 1], a[..., 0]
    return S - np.swapaxes(S, -1, -2)


def test_state_layout_is_named_and_contiguous():
    parts = (POS, VEL, QUAT, OMEGA)
    assert [p.start for p in parts] == [0, POS.stop, VEL.stop, QUAT.stop] and OMEGA.stop == N_STATE
    assert (PURSUER, EVADER) == (0, 1)


def test_quaternion_formulas_3_54_to_3_58_match_the_package_rotations():
    q = _random_quats(200)
    R = quat_to_rotation(q)
    v = RNG.normal(size=(200, 3))
    assert np.allclose(quat_rotate(q, v), np.einsum("...ij,...j->...i", R, v), atol=1e-14)
    assert np.allclose(force_direction(q), R[..., :, 0], atol=1e-15)  # corrected (3.57) = N'(q) e1
    S = _seed_S(q[:, 1:])
    rodrigues = np.eye(3) - 2 * q[:, :1, None] * S + 2 * S @ S  # (3.56) with the seed's S
    assert np.allclose(rodrigues, R, atol=1e-14)
    J = J_matrix(q)
    assert np.allclose(J @ np.swapaxes(J, -1, -2), np.eye(3), atol=1e-15)
    assert np.allclose(np.einsum("...ij,...j->...i", J, q), 0.0, atol=1e-15)
    w = RNG.normal(size=(200, 3))
    q_dot = 0.5 * np.einsum("...ji,...j->...i", J, w)  # (3.54): 1/2 J' w
    assert np.allclose(q_dot, quat_rate(q, w), atol=1e-15)
    assert np.allclose(body_rates_358(q, q_dot), w, atol=1e-14)  # (3.58) inverts (3.54)
    h = 1e-6  # and (3.54) is the kinematics of v_E = R v_B with body rates: R' = R [w]x
    R1 = quat_to_rotation(q + h * q_dot)
    R0 = quat_to_rotation(q - h * q_dot)
    wx = np.einsum("...ji,...jk->...ik", R, (R1 - R0) / (2 * h))
    assert np.allclose(wx[:, 2, 1], w[:, 0], atol=1e-8) and np.allclose(wx[:, 0, 2], w[:, 1], atol=1e-8)


def test_corrected_3_57_reproduces_the_force_direction_and_the_printed_one_does_not():
    f = RNG.normal(size=(2000, 3)) * [10, 10, 10] + [0, 0, 9.81]
    b = _unit(f)
    for roll in (0.0, 0.7):
        q_quat = desired_attitude(f, chart=ThrustChart(roll=roll)).q
        q_eul = euler_route_quaternion(f, roll)
        for q in (q_quat, q_eul):
            assert np.max(np.abs(np.linalg.norm(q, axis=-1) - 1.0)) < 1e-15
            assert np.max(np.abs(quat_to_rotation(q)[..., :, 0] - b)) < 1e-12  # independent rotation code
            assert np.max(np.abs(force_direction(q) - b)) < 1e-12  # the corrected (3.57)
        assert np.max(np.abs(seed_roll_357(q_eul) - roll)) < 1e-12  # (3.57)'s roll equation holds
        _, eta = euler_attitude(f, roll)
        assert np.allclose(np.abs(np.sum(euler_to_quat(eta) * q_eul, axis=-1)), 1.0, atol=1e-14)
    printed = seed_force_direction_357(q_eul)
    assert np.max(np.abs(printed - b)) > 0.1  # the printed (3.57) lacks the factor 2 on q1 q2, q1 q3
    assert np.max(np.abs(printed[:, 0] - b[:, 0])) < 1e-12  # its first row is right


def _swinging_force(t, T=2.0, mu=10.0):
    """f(t) = mu [cos s, 0, sin s], s = pi/2 (1 - cos(pi t / T)): horizontal -> vertical (t = T/2) -> horizontal."""
    w = np.pi / T
    s, s1, s2 = np.pi / 2 * (1 - np.cos(w * t)), np.pi / 2 * w * np.sin(w * t), np.pi / 2 * w * w * np.cos(w * t)
    c, sn = np.cos(s), np.sin(s)
    f = mu * np.stack([c, 0 * c, sn], -1)
    f1 = mu * s1[..., None] * np.stack([-sn, 0 * c, c], -1)
    f2 = mu * (s2[..., None] * np.stack([-sn, 0 * c, c], -1) - (s1 ** 2)[..., None] * np.stack([c, 0 * c, sn], -1))
    return f, f1, f2


def test_euler_route_raises_at_gimbal_lock_and_the_quaternion_route_flies_through_it():
    with pytest.raises(SingularAttitudeError, match="gimbal lock"):
        euler_attitude([0.0, 0.0, 9.81])  # hover: theta_d = -pi/2 for a body-x thrust (z up)
    with pytest.raises(SingularAttitudeError, match="gimbal lock"):
        euler_attitude([0.0, 0.0, -3.0])  # thrust straight down: theta_d = +pi/2
    assert abs(euler_attitude([1.0, 0.0, 100.0])[1][1] + np.pi / 2 - 0.01) < 1e-6  # 0.01 rad short of the lock
    body, gains, T = RigidBody(inertia=np.diag([1.0, 2.0, 3.0])), AttitudeGains(), 2.0
    f0 = _swinging_force(np.array(0.0))
    x = np.zeros(7)  # one body's attitude state: q, w, on the desired attitude and rates
    d0 = desired_attitude(*f0)
    x[:4], x[4:] = d0.q, d0.w

    def rhs(x, t):
        des = desired_attitude(*_swinging_force(np.array(t), T))
        tau = attitude_torque(x[:4], x[4:], des, body.inertia, gains)
        Iw = body.inertia @ x[4:]
        return np.concatenate([quat_rate(x[:4], x[4:]), body.inertia_inv @ (tau - np.cross(x[4:], Iw))]), tau

    h, t, worst, torque, raised = 1e-3, 0.0, 0.0, 0.0, False
    for _ in range(int(T / h)):  # RK4 in (x, t), no renormalisation
        k1 = rhs(x, t)[0]
        k2 = rhs(x + 0.5 * h * k1, t + 0.5 * h)[0]
        k3 = rhs(x + 0.5 * h * k2, t + 0.5 * h)[0]
        k4 = rhs(x + h * k3, t + h)[0]
        x, t = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), t + h
        f = _swinging_force(np.array(t), T)[0]
        worst = max(worst, np.linalg.norm(force_direction(x[:4]) - _unit(f)))
        torque = max(torque, np.max(np.abs(rhs(x, t)[1])))
        try:
            euler_attitude(f)
        except SingularAttitudeError:
            raised = True
    assert raised  # the Euler route fails on this path (at t = T/2, theta_d = -pi/2) ...
    with pytest.raises(SingularAttitudeError):
        euler_attitude(_swinging_force(np.array(T / 2), T)[0])
    assert abs(np.linalg.norm(x[:4]) - 1.0) < 1e-10  # ... the quaternion route flies through, unit norm kept
    assert worst < 1e-7 and torque < 20.0  # body x follows f_d; peak torque of this 180-degree swing ~ 8 N m
    assert np.linalg.norm(force_direction(x[:4]) - [-1.0, 0.0, 0.0]) < 1e-7


def test_the_seeds_roll_equation_route_is_discontinuous_at_hover_and_the_quaternion_route_is_not():
    """(3.57) + its ZYX roll equation give the Euler quaternion; near vertical it depends on the approach."""
    def angle(qa, qb):
        return np.arccos(np.clip((np.trace(quat_to_rotation(qa).T @ quat_to_rotation(qb)) - 1) / 2, -1, 1))

    fa, fb = [1e-6, 0.0, 1.0], [0.0, 1e-6, 1.0]  # 1.4e-6 rad apart
    assert abs(angle(euler_route_quaternion(fa, tol=1e-12), euler_route_quaternion(fb, tol=1e-12)) - np.pi / 2) < 1e-6
    assert angle(desired_attitude(fa).q, desired_attitude(fb).q) < 2e-6
    q = euler_to_quat([0.3, -np.pi / 2, 0.2])  # at the lock the roll equation reads atan2(0, 0)
    assert abs(2 * (q[0] * q[1] + q[2] * q[3])) < 1e-15 and abs(1 - 2 * (q[1] ** 2 + q[2] ** 2)) < 1e-15


def test_quaternion_route_rates_are_the_derivatives_of_its_attitude():
    t, h = np.linspace(0.1, 1.9, 7), 1e-5
    d = desired_attitude(*_swinging_force(t))
    qp, qm = desired_attitude(_swinging_force(t + h)[0]).q, desired_attitude(_swinging_force(t - h)[0]).q
    assert np.allclose(d.w, body_rates_358(d.q, (qp - qm) / (2 * h)), atol=1e-8)
    wp, wm = desired_attitude(*_swinging_force(t + h)[:2]).w, desired_attitude(*_swinging_force(t - h)[:2]).w
    assert np.allclose(d.w_dot, (wp - wm) / (2 * h), atol=1e-7)
    with pytest.raises(SingularAttitudeError, match="chart"):
        desired_attitude([0.0, 0.0, -1.0])  # opposite the default chart axis (+z)
    assert np.allclose(force_direction(desired_attitude([0.0, 0.0, -1.0], chart=ThrustChart((1, 0, 0))).q),
                       [0, 0, -1], atol=1e-15)


def test_torque_at_zero_error_is_3_59_and_pure_inversion_does_not_converge():
    inertia = np.diag([1.0, 2.0, 3.0])
    des = desired_attitude(*_swinging_force(np.array([0.3, 0.9])))
    assert np.allclose(attitude_torque(des.q, des.w, des, inertia), seed_torque_359(des, inertia), atol=1e-12)
    body = RigidBody(inertia=inertia)
    hover = desired_attitude([0.0, 0.0, 9.81])  # constant: w_d = 0
    q0 = np.concatenate([[np.cos(0.15)], np.sin(0.15) * _unit(np.array([0.0, 1.0, 1.0]))])  # 0.3 rad off
    errors = {}
    for name, gains in (("pure", AttitudeGains(omega_n=0.0)), ("feedback", AttitudeGains())):
        x = np.concatenate([np.zeros(6), q0, [0.0, 0.2, 0.0]])  # attitude and rate errors

        def f(x, gains=gains):
            tau = attitude_torque(x[QUAT], x[OMEGA], hover, inertia, gains)
            return rigid_derivative(x, np.array(0.0), tau, body)

        for _ in range(1500):
            x = rk4_step(f, x, 1e-3)
        errors[name] = 2 * np.arccos(min(1.0, abs(np.dot(x[QUAT], hover.q))))
    assert errors["pure"] > 0.3  # the inversion alone keeps the rate error and the attitude error grows
    assert errors["feedback"] < 1e-6  # omega_n = 20 rad/s, zeta = 1: e^-30 after 1.5 s


def test_free_rigid_body_conserves_angular_momentum_and_energy():
    body = RigidBody(inertia=np.diag([1.0, 2.0, 3.0]), g=0.0)
    x = np.zeros(N_STATE)
    x[QUAT], x[OMEGA] = _unit(np.array([1.0, 0.2, -0.3, 0.5])), [0.3, 2.0, -0.4]  # near the unstable axis

    def momentum(x):
        return quat_rotate(x[QUAT], body.inertia @ x[OMEGA]), 0.5 * x[OMEGA] @ body.inertia @ x[OMEGA]

    L0, E0 = momentum(x)
    f = lambda s: rigid_derivative(s, np.array(0.0), np.zeros(3), body)
    for _ in range(4000):  # 8 s at 2 ms
        x = rk4_step(f, x, 2e-3)
    L1, E1_ = momentum(x)
    assert np.linalg.norm(L1 - L0) < 1e-9 * np.linalg.norm(L0) and abs(E1_ - E0) < 1e-9 * E0
    assert abs(np.linalg.norm(x[QUAT]) - 1.0) < 1e-10


def test_body_frame_form_3_1_is_the_earth_frame_form_3_3():
    """(3.1) in body axes, m v_B' = m S(w) v_B + N f_g + f_B, is our Earth-frame line for v = N' v_B."""
    body = RigidBody()
    x = np.zeros(N_STATE)
    x[VEL], x[QUAT], x[OMEGA] = [1.0, -2.0, 0.5], _random_quats(1)[0], [0.3, -0.7, 1.1]
    mu = 12.0
    dx = rigid_derivative(x, np.array(mu), np.zeros(3), body)
    N = quat_to_rotation(x[QUAT]).T  # Earth -> body, (3.46)
    w, v_B = x[OMEGA], N @ x[VEL]
    f_g = np.array([0.0, 0.0, -body.mass * body.g])  # z up: the seed's [0, 0, m g] on a z-down axis
    v_B_dot = _seed_S(w) @ v_B + (N @ f_g + mu * E1) / body.mass
    h = 1e-6  # (N')' = -N' S(w) along (3.54): the transport term of (3.1)
    q_dot = dx[QUAT]
    Nt_dot = (quat_to_rotation(x[QUAT] + h * q_dot) - quat_to_rotation(x[QUAT] - h * q_dot)) / (2 * h)
    assert np.allclose(Nt_dot, -N.T @ _seed_S(w), atol=1e-8)
    assert np.allclose(N.T @ v_B_dot + Nt_dot @ v_B, dx[VEL], atol=1e-7)


@pytest.mark.parametrize("game", [PE_5_4, PE_10_9], ids=["pe-5-4", "pe-10-9"])
def test_nash_velocity_jet_matches_chebyshev_derivatives(game):
    ev = ExactValue.of(*params(game))
    x = np.cos(np.pi * (np.arange(41) + 0.5) / 41)
    for d in (0.0, 1e-6, 0.004, 0.06, 0.3, 0.7, -0.45):
        eps = 0.02
        pts = np.repeat((d + eps * x)[:, None], 3, axis=1)
        ref = []
        for v in ev.velocities(pts):
            c = C.chebfit(x, v[:, 0], 30)
            ref.append([C.chebval(0.0, C.chebder(c, k)) / eps ** k for k in range(4)])
        jet = nash_velocity_jet(ev, np.full(3, d))
        for i in (PURSUER, EVADER):
            scale = np.abs(ref[i]).max()
            for k, tol in zip(range(4), (1e-12, 1e-9, 1e-8, 1e-6)):
                assert abs(jet[k, i, 0] - ref[i][k]) <= tol * scale, (d, i, k, jet[k, i, 0], ref[i][k])


def test_nash_velocity_rate_is_the_time_derivative_along_the_kinematic_play():
    ev = ExactValue.of(*params(PE_5_4))
    r = simulate_kinematic(np.array([[-1.0, 0.6, -0.3]]), ev.velocities, None, 1e-3, 0.6, capture_radius=0.05)
    d, vp, ve = r.delta[:, 0], r.v_p[:, 0], r.v_e[:, 0]
    rate_p, rate_e = nash_velocity_rate(ev, d[1:-1], vp[1:-1] - ve[1:-1])
    assert np.allclose(rate_p, (vp[2:] - vp[:-2]) / 2e-3, atol=2e-4 * np.abs(rate_p).max())
    assert np.allclose(rate_e, (ve[2:] - ve[:-2]) / 2e-3, atol=2e-4 * np.abs(rate_e).max())


def test_rk4_order_on_the_closed_loop():
    loop = RigidLoop.build(ExactValue.of(*params(PE_5_4)).game)
    x0 = loop.aligned_start([[0.0, 0.0, 0.0]], [[1.5, -1.0, -0.5]], v_p0=[0.5, 0.0, 0.0])

    def run(h):
        x = x0.copy()
        for _ in range(round(0.4 / h)):
            x = rk4_step(loop.derivative, x, h)
        return x

    ref = run(0.4 / 320)
    e = [np.max(np.abs(run(0.4 / n) - ref)) for n in (20, 40, 80)]
    ratios = [e[0] / e[1], e[1] / e[2]]
    assert all(12.0 < r < 20.0 for r in ratios), ratios


def test_aligned_start_tracks_the_nash_velocities_exactly_without_the_floor():
    """Without flips (evader below the pursuer) the seed's design tracks exactly: |dv(t)| = |dv(0)| e^-5t."""
    b = load_scenario("pe-5-4").to_domain()
    xi_e0 = b.xi_e0 * [1.0, 1.0, -1.0]
    r = simulate_rigid(b.game, b.xi_p0[None], xi_e0[None], dt=b.dt, t_final=5.0, capture_radius=b.capture_radius,
                       floor=None)
    err = r.velocity_error[:, 0]
    law = err[0] * np.exp(-5.0 * r.t)[:, None]
    assert np.max(np.abs(err - law)) < 3e-6 * err[0].max()  # measured 1.4e-6 at dt = 10 ms
    assert np.max(r.attitude_error) < 1e-5 and np.max(np.abs(r.torque)) < 100.0
    assert r.captured[0] and abs(r.t_capture[0] - 1.92543) < 1e-4  # kinematic 1.72545 s: 0.2 s = 1/K later
    assert np.all(np.isfinite(r.states)) and np.all(np.abs(np.linalg.norm(r.states[..., QUAT], axis=-1) - 1) < 1e-14)


def test_pe_5_4_rigid_players_capture_and_obey_3_8():
    """Built-in start (evader above): both players must decelerate their climb faster than g; a body-x thrust
    >= 0 cannot without flipping, the ForceFloor keeps it upright, and (3.8) holds with the force error f~."""
    b = load_scenario("pe-5-4").to_domain()
    r = simulate_rigid(b.game, b.xi_p0[None], b.xi_e0[None], dt=b.dt, t_final=b.t_final,
                       capture_radius=b.capture_radius)
    kin = simulate_kinematic((b.xi_p0[None], b.xi_e0[None]), *ExactValue.of_game(b.game).policies(), 1e-3, 5.0,
                             capture_radius=b.capture_radius)
    assert r.exit_reason == (GameExit.CAPTURED,) and r.captured[0]
    assert kin.t_capture[0] < r.t_capture[0] < 3.0  # measured 2.78501 s (kinematic 1.72545 s)
    f = r.thrust[..., None] * force_direction(r.states[..., QUAT])
    f_err = (f - r.f_desired)[:, 0]  # (K, 2, 3)
    dv = (r.v_desired - r.states[..., VEL])[:, 0]
    h, K = np.diff(r.t), 5.0
    pred = [dv[0]]  # (3.8) by variation of constants, trapezoid on the stored f~
    for k in range(len(h)):
        a = np.exp(-K * h[k])
        pred.append(a * pred[-1] - 0.5 * h[k] * (a * f_err[k] + f_err[k + 1]))
    assert np.max(np.abs(np.array(pred) - dv)) < 0.01  # m/s (measured 0.002), against errors up to 5.3 m/s
    fmax = np.maximum.accumulate(np.linalg.norm(f_err, axis=-1), axis=0)
    bound = np.linalg.norm(dv[0], axis=-1) * np.exp(-K * r.t)[:, None] + fmax / K
    assert np.all(np.linalg.norm(dv, axis=-1) <= bound + 1e-9)  # ISS bound of (3.8), m = 1
    floor_free = np.all(np.linalg.norm(f_err, axis=-1) < 1e-3, axis=-1)
    assert np.all(np.linalg.norm(dv, axis=-1)[floor_free & (r.t < 0.8)] <= 8.7 * np.exp(-K * r.t[floor_free &
                  (r.t < 0.8)])[:, None] + 1e-4)
    assert np.max(r.attitude_error) < 1e-3 and np.max(np.abs(r.torque)) < 200.0 and r.thrust.min() > 2.0


def test_seed_design_on_pe_5_4_flips_the_pursuer_with_a_huge_torque():
    b = load_scenario("pe-5-4").to_domain()
    r = simulate_rigid(b.game, b.xi_p0[None], b.xi_e0[None], dt=0.002, t_final=2.5, capture_radius=b.capture_radius,
                       floor=None)
    assert r.captured[0] and abs(r.t_capture[0] - 1.9254) < 5e-3  # the exact-tracking time (z-mirror above)
    assert np.max(np.abs(r.torque)) > 1e4  # f_d passes within 0.13 N of zero: body x turns over in ~ms
    bx = force_direction(r.states[:, 0, PURSUER, QUAT])
    assert bx[0, 2] > 0.5 and bx[:, 2].min() < -0.9  # pursuer's thrust first up, then pointing down


def test_batched_games_equal_single_games():
    ev = ExactValue.of(*params(PE_5_4))
    xp = RNG.normal(size=(3, 3))
    xe = xp + RNG.normal(size=(3, 3)) * 2 + [0, 0, -1.0]
    rb = simulate_rigid(ev, xp, xe, dt=0.01, t_final=0.6, capture_radius=0.25)
    for i in range(3):
        ri = simulate_rigid(ev, xp[i:i + 1], xe[i:i + 1], dt=0.01, t_final=0.6, capture_radius=0.25)
        n = len(ri.t)
        assert np.allclose(rb.states[:n, i], ri.states[:, 0], atol=1e-12, rtol=0)
        assert rb.exit_reason[i] is ri.exit_reason[0]


def test_constant_evader_full_start_states_and_exits():
    ev = ExactValue.of(*params(PE_5_4))
    r = simulate_rigid(ev, [[0.0, 0.0, 0.0]], [[3.0, 0.0, 0.0]], dt=0.01, t_final=4.0, capture_radius=0.25,
                       evader_velocity=[2.0, 0.0, 0.0], v_e0=[2.0, 0.0, 0.0])
    # the evader holds its set-point; 3e-8 m/s is the ForceFloor's bias at hover (1.5e-7 N / (m K))
    assert r.captured[0] and np.allclose(r.v_e[:, 0], [2.0, 0.0, 0.0], atol=1e-7)
    x0 = r.states[0]
    r2 = simulate_rigid(ev, x0[:, PURSUER], x0[:, EVADER], dt=0.01, t_final=4.0, capture_radius=0.25,
                        evader_velocity=[2.0, 0.0, 0.0])
    assert r2.t_capture[0] == r.t_capture[0]  # full start states reproduce the run
    r3 = simulate_rigid(ev, [[0.0, 0.0, 0.0]], [[3.0, 0.0, 0.0]], dt=0.01, t_final=1.0, capture_radius=0.25,
                        max_rate=1e-6)
    assert r3.exit_reason == (GameExit.DIVERGED,) and "beyond the bounds" in r3.messages[0]
    assert all(np.all(np.isfinite(a)) for a in (r3.states, r3.thrust, r3.torque, r3.q_desired))
    r4 = simulate_rigid(ev, [[0.0, 0.0, 0.0]], [[9.0, 0.0, 0.0]], dt=0.01, t_final=0.3, capture_radius=0.25,
                        sample_every=10)
    assert r4.exit_reason == (GameExit.TIME_LIMIT,) and len(r4.t) == 4 and "closest approach" in r4.messages[0]


def test_bad_inputs_are_named_errors():
    ev = ExactValue.of(*params(PE_5_4))
    kw = {"dt": 0.01, "t_final": 1.0, "capture_radius": 0.25}
    with pytest.raises(GameError, match="starts captured"):
        simulate_rigid(ev, [[0.0, 0.0, 0.0]], [[0.1, 0.0, 0.0]], **kw)
    with pytest.raises(SingularAttitudeError, match="start"):
        simulate_rigid(ev, [[0.0, 0.0, 0.0]], [[0.0, 0.0, 3.0]], chart=ThrustChart((0.0, 0.0, -1.0)), floor=None,
                       **kw)  # the pursuer's desired force points straight up: opposite this chart axis
    with pytest.raises(ShapeError):
        simulate_rigid(ev, [[0.0, 0.0]], [[3.0, 0.0]], **kw)
    with pytest.raises(ParameterError):
        simulate_rigid(ev, [[0.0, 0.0, 0.0]], [[3.0, 0.0, 0.0]], dt=-1.0, t_final=1.0, capture_radius=0.25)
    with pytest.raises(BudgetError):
        simulate_rigid(ev, np.zeros((1000, 3)), np.full((1000, 3), 5.0), dt=1e-4, t_final=50.0, capture_radius=0.25)
    with pytest.raises(ParameterError):
        RigidBody(mass=0.0)
    with pytest.raises(ParameterError):
        AttitudeGains(omega_n=-1.0)
