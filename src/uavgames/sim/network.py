"""Compiled (numba) kernel of networked quadrotors: reference trackers and formation followers.

One kernel advances ``M`` nodes (rows) through control steps ``k0 <= k < k1``; the nodes form ``G``
independent *groups* (one formation, or one set of trackers), so a batch of Monte-Carlo formations is one
call.  Each control step is one parallel loop over the nodes (``numba.prange``, both cores), and each node
runs the whole stack of the numpy reference (:func:`uavgames.sim.quadsim.simulate_law`):

* its desired force: a **reference node** (a tracker, or a formation's leader) uses (2.22) on its reference
  column plus its offset; a **follower** uses (2.43) on its consensus errors (2.35), (2.40), built from what
  each in-link delivers (:class:`uavgames.formation.links.LinkBuffer` semantics: constant, per-link or
  sinusoid delays; without loss, linear interpolation between packets; with loss, the newest delivered
  packet sent no later than ``t - tau``);
* the inversion (2.10)-(2.13), the attitude PID and mixing (2.14)-(2.18), the rotor wrench (2.19)-(2.20),
  and ``substeps`` RK4 steps of the rigid body (2.1)-(2.6) (the formulas of :mod:`uavgames.sim.compiled`).

The link history is a ring of ``depth`` packets per node (``depth`` = the largest look-back the delays and
the drawn loss pattern need, computed exactly before the run), so memory does not grow with the run.  A
node's state at step ``k + 1`` is written to the ring at the end of its step ``k``; the packets read in step
``k`` are all older, so one parallel loop per step is race-free (the leaders' positions, logged as the
followers' targets, are double-buffered the same way).

A node that fails (non-finite or infeasible desired force, non-finite commands, a state out of bounds)
records the step and the reason and marks its group failed from the next step on, so every node of the group
finishes the step in which one failed (what the reference's exit handling looks at) and none goes further.
Nothing is allocated inside the kernel.
"""

from __future__ import annotations

import math

import numba

from uavgames.sim.compiled import (C_G, C_K, C_MASS, C_MIN_FZ, C_WEIGHT, attitude_rotors, axpy, deriv, rk4_end,
                                   still, wrench)

__all__ = ["MET_SUM_SQ", "MET_MAX", "MET_LAST", "MET_TILT", "MET_THRUST", "MET_WINDOW", "MET_MARK", "MET_COUNT",
           "N_MET", "FAIL_FORCE", "FAIL_INFEASIBLE", "FAIL_COMMAND", "FAIL_STATE", "REFERENCE", "FOLLOWER", "LEADER",
           "max_lookback", "net_steps", "net_steps_serial"]

#: node kinds: a reference tracker, a formation follower, a formation leader (a reference node whose state
#: the group's followers log as their target)
REFERENCE, FOLLOWER, LEADER = 0, 1, 2
#: columns of the running metrics ``mets``
MET_SUM_SQ, MET_MAX, MET_LAST, MET_TILT, MET_THRUST, MET_WINDOW, MET_MARK, MET_COUNT = range(8)
N_MET = 8
#: failure codes in ``fail_code`` (0: none)
FAIL_FORCE, FAIL_COMMAND, FAIL_STATE, FAIL_INFEASIBLE = 1, 2, 3, 4
_TWO_PI = 2.0 * math.pi


def _net_steps(k0, k1, n, x, mem, kind, col, off, accm, kp, kd, group, lead_slot,
               rp, esrc, ew, eoff, etau, eamp, ephase, period, sinus, interp, delivered, deg,
               hist, lead_state, every, Tp,
               pos, vel, acc, yaw, c, P, D, Ig, ideal, bounds, Tc, dt, ns, store_every, row0,
               mets, k_window, k_mark,
               gfail, gpend, fail_step, fail_code,
               o_states, o_pos_ref, o_vel_ref, o_force, o_euler, o_thrust, o_torque, o_rotor):
    """Control steps ``k0 <= k < k1`` of every node (see the module doc); ``n`` is the last step of the run.

    State ``x`` (M, 12) and memory ``mem`` (M, 6: PID integrals, previous desired Euler angles) are
    updated in place; samples ``k % store_every == 0`` go to row ``k // store_every - row0`` of the outputs
    (``store_every`` 0: none; ``row0`` > 0 when the outputs are a buffer reused while the samples stream
    out).  ``mets`` (M, 8) accumulates every step's running metrics (columns
    ``MET_*``: sum of squared and max position errors, the last error, max tilt, thrust sum and count from
    step ``k_window`` on, the error at step ``k_mark``, the number of steps)."""
    depth = hist.shape[0]
    h = 0.5 * dt
    h6 = dt / 6.0
    mass = c[C_MASS]
    for k in range(k0, k1):
        t = k * Tc
        last = k // every  # newest packet sent
        cur = k % 2
        store = store_every > 0 and k % store_every == 0
        row = k // store_every - row0 if store_every > 0 else 0
        for g in range(gfail.shape[0]):  # a group whose node failed in step k - 1 stops now: all its nodes
            if gpend[g]:                 # finish the step in which one failed (the reference's exit needs them)
                gfail[g] = 1
        for i in numba.prange(x.shape[0]):
            g = group[i]
            if gfail[g]:
                continue
            m = col[i]
            px, py, pz = x[i, 0], x[i, 1], x[i, 2]
            vx, vy, vz = x[i, 3], x[i, 4], x[i, 5]
            if kind[i] != FOLLOWER:  # (2.22) on the reference column + offset
                rx, ry, rz = pos[k, m, 0] + off[i, 0], pos[k, m, 1] + off[i, 1], pos[k, m, 2] + off[i, 2]
                wx, wy, wz = vel[k, m, 0], vel[k, m, 1], vel[k, m, 2]
                fx = mass * (acc[k, m, 0] + kd[i, 0] * (wx - vx) + kp[i, 0] * (rx - px))
                fy = mass * (acc[k, m, 1] + kd[i, 1] * (wy - vy) + kp[i, 1] * (ry - py))
                fz = mass * (acc[k, m, 2] + kd[i, 2] * (wz - vz) + kp[i, 2] * (rz - pz))
            else:  # (2.43) on the consensus errors from the in-links
                epx = epy = epz = evx = evy = evz = 0.0
                for e in range(rp[i], rp[i + 1]):
                    tau = etau[e]
                    if sinus:
                        tau = etau[e] + eamp[e] * math.sin(_TWO_PI * t / period + ephase[e])
                    s = max(t - tau, 0.0) / Tp
                    p0 = min(math.floor(s + 1e-9), last)
                    j = esrc[e]
                    if interp[e]:
                        frac = min(max(s - p0, 0.0), 1.0)
                        p1 = min(p0 + 1, last)
                        if p1 <= p0:
                            frac = 0.0
                        a0, a1 = p0 % depth, p1 % depth
                        b = 1.0 - frac
                        qx = b * hist[a0, j, 0] + frac * hist[a1, j, 0]
                        qy = b * hist[a0, j, 1] + frac * hist[a1, j, 1]
                        qz = b * hist[a0, j, 2] + frac * hist[a1, j, 2]
                        ux = b * hist[a0, j, 3] + frac * hist[a1, j, 3]
                        uy = b * hist[a0, j, 4] + frac * hist[a1, j, 4]
                        uz = b * hist[a0, j, 5] + frac * hist[a1, j, 5]
                    else:
                        q = p0
                        while not delivered[q, e]:  # packet 0 is always delivered
                            q -= 1
                        a0 = q % depth
                        qx, qy, qz = hist[a0, j, 0], hist[a0, j, 1], hist[a0, j, 2]
                        ux, uy, uz = hist[a0, j, 3], hist[a0, j, 4], hist[a0, j, 5]
                    w = ew[e]
                    epx += w * (qx - eoff[e, 0])
                    epy += w * (qy - eoff[e, 1])
                    epz += w * (qz - eoff[e, 2])
                    evx += w * ux
                    evy += w * uy
                    evz += w * uz
                d = deg[i]
                epx -= d * (px - off[i, 0])
                epy -= d * (py - off[i, 1])
                epz -= d * (pz - off[i, 2])
                evx -= d * vx
                evy -= d * vy
                evz -= d * vz
                a = accm[i]
                fx = mass * (a * acc[k, m, 0] + kd[i, 0] * evx + kp[i, 0] * epx)
                fy = mass * (a * acc[k, m, 1] + kd[i, 1] * evy + kp[i, 1] * epy)
                fz = mass * (a * acc[k, m, 2] + kd[i, 2] * evz + kp[i, 2] * epz)
                ls = lead_slot[g]  # logged target: the leader's actual position + Delta_i
                rx = lead_state[cur, ls, 0] + off[i, 0]
                ry = lead_state[cur, ls, 1] + off[i, 1]
                rz = lead_state[cur, ls, 2] + off[i, 2]
                wx, wy, wz = lead_state[cur, ls, 3], lead_state[cur, ls, 4], lead_state[cur, ls, 5]
            fz += c[C_WEIGHT]
            if store:
                for jj in range(12):
                    o_states[row, i, jj] = x[i, jj]
                o_pos_ref[row, i, 0], o_pos_ref[row, i, 1], o_pos_ref[row, i, 2] = rx, ry, rz
                o_vel_ref[row, i, 0], o_vel_ref[row, i, 1], o_vel_ref[row, i, 2] = wx, wy, wz
                o_force[row, i, 0], o_force[row, i, 1], o_force[row, i, 2] = fx, fy, fz
            if not (math.isfinite(fx) and math.isfinite(fy) and math.isfinite(fz)):
                fail_step[i], fail_code[i], gpend[g] = k, FAIL_FORCE, 1
                continue
            if not fz > c[C_MIN_FZ]:
                fail_step[i], fail_code[i], gpend[g] = k, FAIL_INFEASIBLE, 1
                continue
            # inversion (2.10)-(2.13)
            psi = yaw[k, m]
            sp, cp = math.sin(psi), math.cos(psi)
            theta_d = math.atan((fx * cp + fy * sp) / fz)
            ct = math.cos(theta_d)
            phi_d = math.atan(ct * (fx * sp - fy * cp) / fz)
            cphi_ctheta = math.cos(phi_d) * ct
            mu_d = fz / cphi_ctheta
            wdot = mu_d / mass - c[C_G] * cphi_ctheta
            if ideal:  # Assumption 1 literally: the attitude is the commanded one, the thrust mu_d, no torque
                x[i, 6], x[i, 7], x[i, 8] = phi_d, theta_d, psi
                x[i, 9] = x[i, 10] = x[i, 11] = 0.0
                if store:
                    for jj in range(6, 12):
                        o_states[row, i, jj] = x[i, jj]
                mu, t0, t1, t2 = mu_d, 0.0, 0.0, 0.0
                w1 = w2 = w3 = w4 = math.sqrt(mu_d / (4.0 * c[C_K]))
            else:
                # attitude loop (2.14)-(2.18) with the node's PID memory, then the rotor wrench (2.19)-(2.20)
                w1, w2, w3, w4 = attitude_rotors(phi_d, theta_d, psi, wdot, x[i, 6], x[i, 7], x[i, 8], x[i, 9],
                                                 x[i, 10], x[i, 11], mem[i], k == 0, P, D, Ig, Tc, c)
                mu, t0, t1, t2 = wrench(w1, w2, w3, w4, c)
            if store:
                o_euler[row, i, 0], o_euler[row, i, 1], o_euler[row, i, 2] = phi_d, theta_d, psi
                o_thrust[row, i] = mu
                o_torque[row, i, 0], o_torque[row, i, 1], o_torque[row, i, 2] = t0, t1, t2
                o_rotor[row, i, 0], o_rotor[row, i, 1], o_rotor[row, i, 2], o_rotor[row, i, 3] = w1, w2, w3, w4
            if not (math.isfinite(phi_d) and math.isfinite(theta_d) and math.isfinite(psi) and math.isfinite(mu)
                    and math.isfinite(t0) and math.isfinite(t1) and math.isfinite(t2) and math.isfinite(w1)
                    and math.isfinite(w2) and math.isfinite(w3) and math.isfinite(w4)):
                fail_step[i], fail_code[i], gpend[g] = k, FAIL_COMMAND, 1
                continue
            # running metrics of step k (sim.metrics.tracking_metrics' formulas on the sample of step k)
            ex, ey, ez = rx - px, ry - py, rz - pz
            err = math.sqrt(ex * ex + ey * ey + ez * ez)
            mets[i, MET_SUM_SQ] += err * err
            mets[i, MET_MAX] = max(mets[i, MET_MAX], err)
            mets[i, MET_LAST] = err
            mets[i, MET_TILT] = max(mets[i, MET_TILT], max(abs(x[i, 6]), abs(x[i, 7])))
            if k >= k_window:
                mets[i, MET_THRUST] += mu
                mets[i, MET_WINDOW] += 1.0
            if k == k_mark:
                mets[i, MET_MARK] = err
            mets[i, MET_COUNT] += 1.0
            if k == n:
                continue
            xs = (x[i, 0], x[i, 1], x[i, 2], x[i, 3], x[i, 4], x[i, 5],
                  x[i, 6], x[i, 7], x[i, 8], x[i, 9], x[i, 10], x[i, 11])
            for _ in range(ns):  # RK4 (integrate.rk4_step), mu and tau held over the control period
                if ideal:  # the attitude held: only position and velocity move
                    q1 = still(deriv(xs, mu, t0, t1, t2, c))
                    q2 = still(deriv(axpy(xs, h, q1), mu, t0, t1, t2, c))
                    q3 = still(deriv(axpy(xs, h, q2), mu, t0, t1, t2, c))
                    q4 = still(deriv(axpy(xs, dt, q3), mu, t0, t1, t2, c))
                else:
                    q1 = deriv(xs, mu, t0, t1, t2, c)
                    q2 = deriv(axpy(xs, h, q1), mu, t0, t1, t2, c)
                    q3 = deriv(axpy(xs, h, q2), mu, t0, t1, t2, c)
                    q4 = deriv(axpy(xs, dt, q3), mu, t0, t1, t2, c)
                xs = rk4_end(xs, h6, q1, q2, q3, q4)
            bad = False
            for jj in range(12):
                x[i, jj] = xs[jj]
                if not abs(xs[jj]) <= bounds[jj]:  # also True for NaN
                    bad = True
            if bad:
                fail_step[i], fail_code[i], gpend[g] = k, FAIL_STATE, 1
                continue
            if (k + 1) % every == 0:  # the packet of step k + 1 (read from step k + 1 on)
                a0 = ((k + 1) // every) % depth
                for jj in range(6):
                    hist[a0, i, jj] = xs[jj]
            if kind[i] == LEADER:
                for jj in range(6):
                    lead_state[1 - cur, lead_slot[g], jj] = xs[jj]


#: the kernel with one parallel loop per step (large networks) and a serial one (small networks, where a
#: parallel region per step would cost more than the step)
net_steps = numba.njit(parallel=True, fastmath=False, cache=True)(_net_steps)
net_steps_serial = numba.njit(parallel=False, fastmath=False, cache=True)(_net_steps)


@numba.njit(cache=True)
def max_lookback(delivered):
    """Longest run of lost packets on any link of the (P, E) delivery mask (packet 0 is delivered): how many
    packets further back than ``t - tau`` a receiver may have to reach for the newest delivered one."""
    worst = 0
    for e in range(delivered.shape[1]):
        run = 0
        for p in range(delivered.shape[0]):
            run = 0 if delivered[p, e] else run + 1
            worst = max(worst, run)
    return worst
