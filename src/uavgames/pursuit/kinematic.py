"""Batched simulation of the kinematic pursuit-evasion game (3.9) for many games at once.

``xi_p' = pi_p(delta)``, ``xi_e' = pi_e(delta)``, ``delta = xi_p - xi_e`` (3.9)-(3.12), advanced
with fixed-step classical RK4 (:func:`uavgames.sim.integrate.rk4_step`) and the policies
evaluated in closed loop at every stage.  Each game stops on its own:

* ``CAPTURED`` when ``|delta| <= capture_radius`` (``r_p + r_e``, Fig. 16): the crossing is
  located inside the step by a safeguarded regula falsi (Illinois) on the step fraction
  ``theta``, each trial being a fresh RK4 step of length ``theta dt`` from the start of the
  step.  The event time is therefore as accurate as the RK4 solution itself (local error
  ``O(dt^5)``), not limited by an interpolant.  A crossing that enters and leaves the ball
  within one step is not seen (choose ``dt`` well below ``capture_radius / (lam_p + lam_e)``);
* ``DIVERGED`` when a policy returns a non-finite velocity or ``|delta|`` exceeds ``max_distance``;
  the game is frozen at its last finite state;
* ``TIME_LIMIT`` at ``t_final``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavgames.core.arrays import readonly
from uavgames.errors import BudgetError, GameError, NotFiniteError, ParameterError, ShapeError
from uavgames.sim.integrate import rk4_step

__all__ = ["MAX_STORED_BYTES", "GameExit", "KinematicResult", "simulate_kinematic"]

Policy = Callable[[NDArray], NDArray]

#: Stored samples (positions and velocities of both players) may use at most this many bytes.
MAX_STORED_BYTES = 2 ** 30
_MAX_EVENT_ITER = 100


class GameExit(str, Enum):
    """Why one game of a batch ended."""

    CAPTURED = "captured"  #: |delta| reached the capture radius
    TIME_LIMIT = "time-limit"  #: t_final reached without capture
    DIVERGED = "diverged"  #: non-finite velocity or |delta| > max_distance


@dataclass(frozen=True, eq=False)
class KinematicResult:
    """Trajectories of a batch of ``G`` kinematic games in ``n`` dimensions.

    After a game ends its stored positions stay at the end state and its velocities are zero.

    Attributes
    ----------
    t : (K,) array
        Sample times [s] (every ``sample_every`` steps, and ``t_final``).
    xi_p, xi_e : (K, G, n) arrays
        Positions of pursuer and evader [m].
    v_p, v_e : (K, G, n) arrays
        Velocities commanded at the samples [m/s].
    exit_reason : tuple of GameExit
        Per game.
    captured : (G,) bool array
    t_capture : (G,) array
        Capture time [s]; ``inf`` for games not captured.
    t_end : (G,) array
        Time each game ended (capture, divergence or ``t_final``).
    xi_p_end, xi_e_end : (G, n) arrays
        Positions at ``t_end`` (at capture: the located event state).
    min_distance : (G,) array
        Smallest ``|delta|`` over all integration steps and the event [m].
    capture_radius, dt : float
    """

    t: NDArray
    xi_p: NDArray
    xi_e: NDArray
    v_p: NDArray
    v_e: NDArray
    exit_reason: tuple[GameExit, ...]
    captured: NDArray
    t_capture: NDArray
    t_end: NDArray
    xi_p_end: NDArray
    xi_e_end: NDArray
    min_distance: NDArray
    capture_radius: float
    dt: float

    @property
    def delta(self) -> NDArray:
        """Relative positions ``xi_p - xi_e`` (3.10), ``(K, G, n)``."""
        return self.xi_p - self.xi_e


def _start_positions(start: ArrayLike | tuple[ArrayLike, ArrayLike]) -> tuple[NDArray, NDArray]:
    if isinstance(start, tuple):
        if len(start) != 2:
            raise ShapeError("start must be delta0 (G, n) or a pair (xi_p0, xi_e0)")
        xp, xe = (np.atleast_2d(np.asarray(a, dtype=float)) for a in start)
    else:
        xp = np.atleast_2d(np.asarray(start, dtype=float))
        xe = np.zeros_like(xp)
    if xp.ndim != 2 or xp.shape != xe.shape:
        raise ShapeError(f"start positions must be (G, n) arrays of the same shape, got {xp.shape} and {xe.shape}")
    if not (np.all(np.isfinite(xp)) and np.all(np.isfinite(xe))):
        raise NotFiniteError("start positions contain NaN or infinity; pass finite positions [m]")
    return xp.copy(), xe.copy()


def _check_numbers(dt: float, t_final: float, capture_radius: float, max_distance: float, sample_every: int) -> None:
    for name, val in (("dt", dt), ("t_final", t_final), ("capture_radius", capture_radius),
                      ("max_distance", max_distance)):
        if isinstance(val, bool) or not np.isfinite(val) or val <= 0.0:
            raise ParameterError(f"{name} must be a positive finite number, got {val!r}")
    if isinstance(sample_every, bool) or int(sample_every) != sample_every or sample_every < 1:
        raise ParameterError(f"sample_every must be an integer >= 1, got {sample_every!r}")


def _velocity(policy_p: Callable, policy_e: Policy | None) -> Callable[[NDArray], NDArray]:
    """``x = (m, 2, n)`` stacked positions -> stacked velocities (NaN marks a failed policy)."""

    def f(x: NDArray) -> NDArray:
        d = x[:, 0] - x[:, 1]
        ok = np.all(np.isfinite(d), axis=-1)
        d = np.where(ok[:, None], d, 0.0)
        vp, ve = policy_p(d) if policy_e is None else (policy_p(d), policy_e(d))
        v = np.stack([np.asarray(vp, dtype=float), np.asarray(ve, dtype=float)], axis=1)
        if v.shape != x.shape:
            raise ShapeError(f"policies must map delta {d.shape} to velocities of the same shape, got {v.shape}")
        return np.where(ok[:, None, None], v, np.nan)

    return f


def _locate_capture(f, x0: NDArray, h: float, radius: float) -> tuple[NDArray, NDArray]:
    """Step fraction ``theta`` in (0, 1] and state where ``|delta| = radius`` (Illinois regula falsi)."""

    def g(theta: NDArray) -> tuple[NDArray, NDArray]:
        x = rk4_step(f, x0, (theta * h)[:, None, None])
        return np.linalg.norm(x[:, 0] - x[:, 1], axis=-1) - radius, x

    m = x0.shape[0]
    a, b = np.zeros(m), np.ones(m)
    ga = np.linalg.norm(x0[:, 0] - x0[:, 1], axis=-1) - radius  # > 0
    gb, _ = g(b)  # <= 0
    side = np.zeros(m, dtype=int)
    tol = 4.0 * np.finfo(float).eps
    for _ in range(_MAX_EVENT_ITER):
        denom = np.where(gb != ga, gb - ga, -1.0)
        theta = np.where(gb != ga, np.clip((a * gb - b * ga) / denom, a, b), b)
        gt, xt = g(theta)
        right = gt > 0.0  # the root lies in [theta, b]: theta replaces a
        gb = np.where(right & (side == 1), 0.5 * gb, gb)  # Illinois: b kept twice, halve its value
        ga = np.where(~right & (side == -1), 0.5 * ga, ga)
        a, ga = np.where(right, theta, a), np.where(right, gt, ga)
        b, gb = np.where(right, b, theta), np.where(right, gb, gt)
        side = np.where(right, 1, -1)
        if np.all((b - a <= tol) | (np.abs(gt) <= tol * radius)):
            break
    return theta, xt  # the last trial: within 4 eps of the crossing in theta or in |delta| / radius


def simulate_kinematic(start: ArrayLike | tuple[ArrayLike, ArrayLike], policy_p: Callable, policy_e: Policy | None,
                       dt: float, t_final: float, *, capture_radius: float, max_distance: float = 1e6,
                       sample_every: int = 1) -> KinematicResult:
    """Simulate ``G`` kinematic games (3.9) in closed loop until capture or ``t_final``.

    Parameters
    ----------
    start : (G, n) array_like, or a pair ``(xi_p0, xi_e0)`` of (G, n) arrays
        ``delta0 = xi_p0 - xi_e0`` (the evader then starts at the origin) or both start positions.
    policy_p, policy_e : callable
        ``delta (m, n) -> v (m, n)``: pursuer and evader velocity policies (3.12), e.g.
        :func:`uavgames.pursuit.value.nash_policies`.  Called with any subset of games.
        ``policy_e=None``: ``policy_p`` is a joint policy ``delta -> (v_p, v_e)``, e.g.
        :meth:`uavgames.pursuit.value.ExactValue.velocities` (one gradient solve per stage).
    dt : float
        RK4 step [s] (the last step is shortened to end at ``t_final``).
    t_final : float
        Time limit [s].
    capture_radius : float
        ``r_p + r_e`` [m]: capture when ``|delta| <= capture_radius``.
    max_distance : float
        ``|delta|`` beyond which a game counts as diverged [m].
    sample_every : int
        Store every ``sample_every``-th step (and the last).

    Returns
    -------
    KinematicResult

    Raises
    ------
    GameError
        A game starts inside the capture radius (it is over before it starts).
    BudgetError
        The stored samples would exceed :data:`MAX_STORED_BYTES`.
    """
    _check_numbers(dt, t_final, capture_radius, max_distance, sample_every)
    xp, xe = _start_positions(start)
    G, n = xp.shape
    d0 = np.linalg.norm(xp - xe, axis=-1)
    if np.any(d0 <= capture_radius):
        i = int(np.argmax(d0 <= capture_radius))
        raise GameError(f"game {i} starts captured: |delta0| = {d0[i]:.6g} m <= capture radius r_p + r_e = "
                        f"{capture_radius:.6g} m; start the players farther apart")
    n_steps = max(1, int(np.ceil(t_final / dt - 1e-9)))
    n_samples = n_steps // sample_every + 2
    if 4 * n_samples * G * n * 8 > MAX_STORED_BYTES:
        raise BudgetError(f"{n_samples} samples x {G} games x {n} axes need {4 * n_samples * G * n * 8 / 2**30:.2f} "
                          f"GiB (budget {MAX_STORED_BYTES / 2**30:.0f} GiB); raise sample_every or dt, or split "
                          f"the batch")
    return _run(xp, xe, _velocity(policy_p, policy_e), float(dt), float(t_final), n_steps, float(capture_radius),
                float(max_distance), int(sample_every))


def _run(xp, xe, f, dt, t_final, n_steps, radius, max_distance, sample_every) -> KinematicResult:
    G = xp.shape[0]
    x = np.stack([xp, xe], axis=1)
    active = np.ones(G, dtype=bool)
    exits = [GameExit.TIME_LIMIT] * G
    t_end = np.full(G, t_final)
    t_cap = np.full(G, np.inf)
    min_d = np.linalg.norm(xp - xe, axis=-1)
    v = f(x)
    if not np.all(np.isfinite(v)):
        raise NotFiniteError("a policy returned NaN or infinity at the start positions")
    times, xs, vs = [0.0], [x.copy()], [v.copy()]
    t = 0.0
    for k in range(1, n_steps + 1):
        h = min(dt, t_final - t)
        idx = np.flatnonzero(active)
        x_new = rk4_step(f, x[idx], h)
        d_new = np.linalg.norm(x_new[:, 0] - x_new[:, 1], axis=-1)
        bad = ~np.all(np.isfinite(x_new), axis=(1, 2)) | (d_new > max_distance)
        hit = ~bad & (d_new <= radius)
        for i in idx[bad]:
            exits[i], t_end[i] = GameExit.DIVERGED, t
        if np.any(hit):
            theta, x_hit = _locate_capture(f, x[idx[hit]], h, radius)
            x_new[hit] = x_hit
            d_new[hit] = np.linalg.norm(x_hit[:, 0] - x_hit[:, 1], axis=-1)
            for i, th in zip(idx[hit], theta):
                exits[i], t_end[i], t_cap[i] = GameExit.CAPTURED, t + th * h, t + th * h
        keep = ~bad
        x[idx[keep]] = x_new[keep]
        min_d[idx[keep]] = np.minimum(min_d[idx[keep]], d_new[keep])
        active[idx[bad | hit]] = False
        t = t_final if k == n_steps else k * dt
        if k % sample_every == 0 or k == n_steps or not np.any(active):
            v = np.zeros_like(x)
            if np.any(active):
                v[active] = f(x[active])
                failed = active & ~np.all(np.isfinite(v), axis=(1, 2))
                for i in np.flatnonzero(failed):
                    exits[i], t_end[i] = GameExit.DIVERGED, t
                active &= ~failed
                v[failed] = 0.0
            times.append(t)
            xs.append(x.copy())
            vs.append(v)
        if not np.any(active):
            break
    X, Vs = np.stack(xs), np.stack(vs)
    captured = np.array([e is GameExit.CAPTURED for e in exits])
    return KinematicResult(
        t=readonly(times), xi_p=readonly(X[:, :, 0]), xi_e=readonly(X[:, :, 1]), v_p=readonly(Vs[:, :, 0]),
        v_e=readonly(Vs[:, :, 1]), exit_reason=tuple(exits), captured=readonly(captured, bool),
        t_capture=readonly(t_cap), t_end=readonly(t_end), xi_p_end=readonly(x[:, 0]), xi_e_end=readonly(x[:, 1]),
        min_distance=readonly(min_d), capture_radius=radius, dt=dt)
