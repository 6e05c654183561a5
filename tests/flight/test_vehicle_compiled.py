"""The virtual vehicle's physics runs compiled (``sim.compiled.inner_loop`` and ``rigid_body_rk4``).  Each must
equal the numpy formulas it replaces -- ``attitude.attitude_control`` then ``quadrotor.rotor_wrench``, and
``integrate.rk4_step`` of ``quadrotor.dynamics`` -- on random states and command sequences (the PID memory
carried from sample to sample, yaw commands across +-pi, clipped rotors), and a whole flight of ticks of a
``VirtualVehicle`` must equal the same cascade stepped in numpy."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uavgames.control.attitude import AttitudePID, AttitudeState, attitude_control
from uavgames.flight import vehicle as V
from uavgames.models.quadrotor import QuadrotorParams, dynamics, rotor_wrench
from uavgames.sim.compiled import constants, inner_loop, rigid_body_rk4
from uavgames.sim.integrate import rk4_step

RTOL = 1e-12


def _gains(pid: AttitudePID):
    return tuple(np.array(g, dtype=float) for g in (pid.P, pid.D, pid.I))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_inner_loop_equals_attitude_control_and_rotor_wrench_sample_by_sample(seed):
    rng = np.random.default_rng(seed)
    p = QuadrotorParams(mass=0.3 + rng.random())
    pid = AttitudePID(P=tuple(rng.uniform(1, 10, 3)), D=tuple(rng.uniform(1, 10, 3)), I=tuple(rng.uniform(0, 3, 3)))
    c, g = constants(p), _gains(pid)
    state, mem, first = AttitudeState.zeros(), np.zeros((1, 6)), True
    clipped = 0
    for k in range(400):
        x = rng.normal(size=12) * np.r_[np.ones(6), 0.4, 0.4, 3.0, 2.0, 2.0, 2.0]
        eta_d = np.array([rng.normal() * 0.3, rng.normal() * 0.3, math.pi * (2 * rng.random() - 1)])
        wdot = float(rng.normal() * 20.0)
        period = 0.002 if k % 3 else 0.01
        want_rotor, state, _ = attitude_control(state, x[6:9], x[9:12], eta_d, np.float64(wdot), p, pid, period)
        want_mu, want_tau = rotor_wrench(p, want_rotor)
        rotor, mu, tau = (a[0] for a in inner_loop(x[None], eta_d[None], np.array([wdot]), mem, first, *g, period, c))
        first = False
        np.testing.assert_allclose(rotor, want_rotor, rtol=RTOL, atol=1e-9)
        np.testing.assert_allclose(mu, want_mu, rtol=RTOL)
        np.testing.assert_allclose(tau, want_tau, rtol=1e-10, atol=1e-12 * float(want_mu))
        np.testing.assert_allclose(mem[0, :3], state.integral, rtol=RTOL, atol=1e-15)
        np.testing.assert_array_equal(mem[0, 3:], state.eta_des_prev)
        clipped += bool(np.any(want_rotor == 0.0) or np.any(want_rotor == p.omega_max))
    assert clipped > 20  # the clipping to [0, omega_max] was exercised


def test_the_first_sample_has_no_euler_rate_term():
    p, pid = QuadrotorParams(), AttitudePID()
    x = np.zeros(12)
    eta_d = np.array([0.2, -0.1, 3.0])
    want, _, rates = attitude_control(AttitudeState.zeros(), x[6:9], x[9:12], eta_d, np.float64(0.0), p, pid, 0.002)
    assert not rates.any()
    rotor, _, _ = inner_loop(x[None], eta_d[None], np.zeros(1), np.full((1, 6), 7.0), True, *_gains(pid), 0.002,
                             constants(p))
    # with first=True the stale memory's previous command is not used (its integrals are: the caller resets)
    mem = np.zeros((1, 6))
    rotor0, _, _ = inner_loop(x[None], eta_d[None], np.zeros(1), mem, True, *_gains(pid), 0.002, constants(p))
    np.testing.assert_allclose(rotor0[0], want, rtol=RTOL)
    assert not np.allclose(rotor[0], want)  # the integrals 7.0 did act
    np.testing.assert_array_equal(mem[0], [0.002 * 0.2, 0.002 * -0.1, 0.002 * 3.0, 0.2, -0.1, 3.0])


@pytest.mark.parametrize("n, ns, with_dw", [(1, 1, False), (4, 1, True), (3, 5, True)])
def test_rigid_body_rk4_equals_rk4_step_of_dynamics(n, ns, with_dw):
    """N vehicles, ``ns`` substeps, with and without the slope term ``dw`` (containment's disturbance)."""
    rng = np.random.default_rng(5 + n)
    p = QuadrotorParams()
    c = constants(p)
    for _ in range(100):
        x = rng.normal(size=(n, 12))
        mu, tau = p.weight * (1 + 0.5 * rng.normal(size=n)), rng.normal(size=(n, 3)) * 0.02
        dw = rng.normal(size=(n, 6)) if with_dw else np.zeros((n, 6))
        dt = float(rng.choice([0.001, 0.002, 0.01]))

        def f(s):
            dx = dynamics(s, mu, tau, p)
            dx[:, :6] += dw
            return dx
        want = x
        for _ in range(ns):
            want = rk4_step(f, want, dt)
        np.testing.assert_allclose(rigid_body_rk4(x, mu, tau, dw, dt, ns, c), want, rtol=RTOL, atol=1e-14)


def test_a_vehicle_flight_equals_the_numpy_cascade_tick_by_tick():
    """A hovering start, then set points that tilt and turn the yaw through pi: the vehicle's state after each
    tick equals attitude_control -> rotor_wrench -> rk4_step(dynamics) with the same set points."""
    v = V.VirtualVehicle(system_id=1, start=(0.0, 0.0, 2.0))
    try:
        assert v.mode is V.Mode.OFFBOARD
        p, pid = v.params, v.pid
        x, state = v.x.copy(), AttitudeState.zeros()
        tilt = 0.0
        for k in range(600):
            eta_d = np.array([0.2 * math.sin(0.01 * k), -0.15 * math.cos(0.013 * k), math.pi - 0.02 * k + 0.5])
            eta_d[2] = (eta_d[2] + math.pi) % (2 * math.pi) - math.pi
            thrust = 0.5 + 0.1 * math.sin(0.02 * k)
            v.sp_eta, v.sp_thrust, v.sp_time = eta_d.copy(), thrust, v.t
            v._physics()
            wdot = thrust * v.thrust_max / p.mass - p.g * math.cos(eta_d[0]) * math.cos(eta_d[1])
            rotor, state, _ = attitude_control(state, x[6:9], x[9:12], eta_d, np.float64(wdot), p, pid, V.DT)
            mu, tau = rotor_wrench(p, rotor)
            x = rk4_step(lambda s: dynamics(s, mu, tau, p), x, V.DT)
            np.testing.assert_allclose(v.x, x, rtol=1e-9, atol=1e-11)
            np.testing.assert_allclose(v.rotor, rotor, rtol=1e-12)
            assert v.mu == pytest.approx(float(mu), rel=1e-12)
            tilt = max(tilt, abs(x[6]), abs(x[7]))
        assert tilt > 0.1 and not v.on_ground  # it flew: tilted, airborne
    finally:
        v.close()
