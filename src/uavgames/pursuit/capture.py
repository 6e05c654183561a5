"""Capture: Theorem 2's conditions, the Lemma 3 capture-time bound (3.34)-(3.35), the Nash
inequalities (3.26).

Capture happens when ``|delta| <= r^p + r^e`` (the sum of the players' collision radii,
Fig. 16; the seed also writes ``r`` for the diagonal of the weights ``R``: the radii are called
``capture_radius`` here).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavgames.core.arrays import readonly
from uavgames.errors import GameError, NotFiniteError, ParameterError, ShapeError
from uavgames.pursuit.game import input_cost
from uavgames.pursuit.value import ExactValue, Theorem2Conditions
from uavgames.sim.integrate import rk4_step

__all__ = ["Lemma3Bound", "NashGaps", "captured", "check_theorem2", "lemma3_bound", "nash_gaps"]

_GOLDEN = (np.sqrt(5.0) - 1.0) / 2.0


def _radius(capture_radius: float) -> float:
    if isinstance(capture_radius, bool) or np.ndim(capture_radius) != 0 or not np.isfinite(capture_radius) \
            or capture_radius <= 0.0:
        raise ParameterError(f"capture_radius (r_p + r_e) must be a positive finite distance [m], "
                             f"got {capture_radius!r}")
    return float(capture_radius)


def captured(delta: ArrayLike, capture_radius: float) -> NDArray:
    """``|delta| <= r_p + r_e`` for ``delta`` of shape ``(..., n)`` (Fig. 16)."""
    d = np.asarray(delta, dtype=float)
    if not np.all(np.isfinite(d)):
        raise NotFiniteError("delta contains NaN or infinity")
    return np.linalg.norm(d, axis=-1) <= _radius(capture_radius)


def _start(delta0: ArrayLike, n: int, capture_radius: float) -> NDArray:
    d = np.atleast_2d(np.asarray(delta0, dtype=float))
    if d.ndim != 2 or d.shape[-1] != n:
        raise ShapeError(f"delta0 must have shape (G, {n}) or ({n},), got {np.shape(delta0)}")
    if not np.all(np.isfinite(d)):
        raise NotFiniteError("delta0 contains NaN or infinity; pass finite relative positions [m]")
    inside = np.linalg.norm(d, axis=-1) <= capture_radius
    if np.any(inside):
        i = int(np.argmax(inside))
        raise GameError(f"game {i} starts captured: |delta0| = {np.linalg.norm(d[i]):.6g} m <= r_p + r_e = "
                        f"{capture_radius:.6g} m; the game is over before it starts")
    return d


def check_theorem2(lam_p: float, lam_e: float, Q: ArrayLike, R_p: ArrayLike, R_e: ArrayLike, *,
                   capture_radius: float | None = None, delta0: ArrayLike | None = None) -> Theorem2Conditions:
    """Check, before any computation, that the game has a value and ends in capture.

    Returns the :class:`~uavgames.pursuit.value.Theorem2Conditions` (``seed_holds`` says whether
    the seed's own, stronger, ``r_e >= r_p`` holds too).

    Raises
    ------
    GameError
        ``lam_p <= lam_e``, ``lam_p / r_p <= lam_e / r_e`` on some axis, or a ``delta0`` already
        inside ``capture_radius``.
    ParameterError
        ``capture_radius`` not positive.
    """
    ev = ExactValue.of(lam_p, lam_e, Q, R_p, R_e)
    if capture_radius is not None:
        radius = _radius(capture_radius)
        if delta0 is not None:
            _start(delta0, ev.game.n, radius)
    return ev.conditions


@dataclass(frozen=True, eq=False)
class Lemma3Bound:
    """The capture-time bound (3.35) and its constants, one entry per initial condition.

    On the sublevel set ``{V <= V(delta0)}`` (which the Nash play never leaves),
    ``a1 |d|^2 <= V(d) <= a2 |d|^2`` and ``dV/dt = -sum_j p_j G_j'(p_j) <= -a3 |d|^2``, hence
    ``|delta(t)| <= b1 |delta0| exp(-b2 (t - t0))`` (3.34) with ``b1 = sqrt(a2 / a1)``,
    ``b2 = a3 / (2 a2)``, and ``t_c <= t0 + log(b1 |delta0| / r) / b2`` (3.35).

    Attributes
    ----------
    a1, a2, a3, b1, b2 : (G,) arrays
    t_bound : (G,) array
        Upper bound on the capture time [s].
    extent : (G, n) array
        Half-widths ``D_j`` of the box that contains the sublevel set (``V_j(D_j) = V(delta0)``).
    """

    a1: NDArray
    a2: NDArray
    a3: NDArray
    b1: NDArray
    b2: NDArray
    t_bound: NDArray
    extent: NDArray


def _extent_gradient(ev: ExactValue, level: NDArray) -> NDArray:
    """Per game and axis, ``P_j >= 0`` with ``V_j = level`` at the point of gradient ``P_j`` (bisection)."""
    n = ev.game.n
    target = np.repeat(level[:, None], n, axis=1)
    lo, hi = np.zeros_like(target), np.ones_like(target)
    for _ in range(2100):
        short = ev.axis_values_of_p(hi) < target
        if not short.any():
            break
        lo, hi = np.where(short, hi, lo), np.where(short, 2.0 * hi, hi)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        below = ev.axis_values_of_p(mid) < target
        lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
        if np.all(hi - lo <= 4.0 * np.finfo(float).eps * hi):
            break
    return hi


def _ratios(ev: ExactValue, p: NDArray) -> tuple[NDArray, NDArray]:
    """``V_j / d_j^2`` and ``p_j G_j'(p_j) / d_j^2`` at gradient ``p > 0`` (``q d^2 = G(p)``)."""
    g = ev.G(p)
    q = ev.game.q
    return q * ev.axis_values_of_p(p) / g, q * p * ev.G_prime(p) / g


def _refine(ev: ExactValue, P: NDArray, u: NDArray, k: NDArray, which: int, sign: float) -> NDArray:
    """Golden-section refinement of ratio ``which`` (times ``sign``: minimise) around grid index ``k``."""
    lo = u[np.maximum(k - 1, 0)]
    hi = u[np.minimum(k + 1, u.size - 1)]

    def F(x):
        return sign * _ratios(ev, P * x)[which]

    x1, x2 = hi - _GOLDEN * (hi - lo), lo + _GOLDEN * (hi - lo)
    f1, f2 = F(x1), F(x2)
    for _ in range(60):
        left = f1 < f2
        hi = np.where(left, x2, hi)
        lo = np.where(left, lo, x1)
        x2n = np.where(left, x1, lo + _GOLDEN * (hi - lo))
        x1n = np.where(left, hi - _GOLDEN * (hi - lo), x2)
        x1, x2 = x1n, x2n
        f1, f2 = F(x1), F(x2)
    return sign * np.minimum(f1, f2)


def _comparison_constants(ev: ExactValue, P: NDArray, n_grid: int) -> tuple[NDArray, NDArray, NDArray]:
    """``a1, a2, a3`` per game over ``0 < p_j <= P_j`` (grid + golden-section refinement + the limits at 0)."""
    g = ev.game
    u = np.unique(np.concatenate([np.geomspace(1e-6, 1.0, n_grid // 2), np.linspace(0.0, 1.0, n_grid // 2 + 1)[1:]]))
    rho_v, rho_d = _ratios(ev, P[:, None, :] * u[None, :, None])  # (G, m, n)
    c2 = (g.lam_p / g.r_p - g.lam_e / g.r_e) / 4.0
    lim_v, lim_d = 0.5 * np.sqrt(g.q / c2), 2.0 * g.q  # limits at p -> 0
    kv_min, kv_max, kd_min = rho_v.argmin(axis=1), rho_v.argmax(axis=1), rho_d.argmin(axis=1)
    a1 = np.minimum(rho_v.min(axis=1), _refine(ev, P, u, kv_min, 0, 1.0))
    a2 = np.maximum(rho_v.max(axis=1), _refine(ev, P, u, kv_max, 0, -1.0))
    a3 = np.minimum(rho_d.min(axis=1), _refine(ev, P, u, kd_min, 1, 1.0))
    a1, a2, a3 = np.minimum(a1, lim_v), np.maximum(a2, lim_v), np.minimum(a3, lim_d)
    return a1.min(axis=1), a2.max(axis=1), a3.min(axis=1)


def lemma3_bound(delta0: ArrayLike, lam_p: float, lam_e: float, Q: ArrayLike, R_p: ArrayLike, R_e: ArrayLike,
                 capture_radius: float, *, t0: float = 0.0, n_grid: int = 512) -> Lemma3Bound:
    """Upper bound (3.35) on the capture time under Nash play, with constants valid for ``delta0``.

    How ``b1``, ``b2`` are obtained: the game separates, ``V = sum_j V_j(delta_j)``, so the
    comparison constants are extremes of scalar functions.  With ``D_j`` the extent of the
    sublevel set ``{V <= V(delta0)}`` along axis ``j``, ``a1 = min_j inf V_j(s)/s^2``,
    ``a2 = max_j sup V_j(s)/s^2`` and ``a3 = min_j inf p_j G_j'(p_j)/s^2`` over ``0 < |s| <= D_j``
    (their limits at 0 are ``sqrt(q/c2)/2``, the same, and ``2 q``, ``c2 = (lam_p/r_p - lam_e/r_e)/4``),
    evaluated on a grid of ``n_grid`` points in ``p`` refined by golden-section search around the
    extreme grid point (numerical extremes, not a certified enclosure).  Then
    ``b1 = sqrt(a2 / a1)``, ``b2 = a3 / (2 a2)``.

    The seed derives (3.34) from a *global* exponential stability (Theorem 3).  That does not hold:
    ``V ~ q |d|^3 / (3 (lam_p - lam_e))`` while ``-dV/dt ~ q |d|^2`` far away (the players close at
    the constant speed ``lam_p - lam_e`` per axis), so ``a2`` grows and ``b2`` shrinks like
    ``1 / |delta0|``: no single ``b1, b2`` serve all initial conditions (seed-notes P6).

    Parameters
    ----------
    delta0 : (G, n) or (n,) array_like
        Initial relative positions, outside the capture radius.
    lam_p, lam_e, Q, R_p, R_e
        Game parameters (Theorem 2 must hold).
    capture_radius : float
        ``r_p + r_e`` [m].
    t0 : float
        Initial time [s].
    n_grid : int
        Grid points per axis for the extremes.

    Returns
    -------
    Lemma3Bound
    """
    ev = ExactValue.of(lam_p, lam_e, Q, R_p, R_e)
    radius = _radius(capture_radius)
    d = _start(delta0, ev.game.n, radius)
    if isinstance(n_grid, bool) or int(n_grid) != n_grid or n_grid < 16:
        raise ParameterError(f"n_grid must be an integer >= 16, got {n_grid!r}")
    level = ev.value(d)
    P = _extent_gradient(ev, level)
    a1, a2, a3 = _comparison_constants(ev, P, int(n_grid))
    b1, b2 = np.sqrt(a2 / a1), a3 / (2.0 * a2)
    t_bound = float(t0) + np.log(b1 * np.linalg.norm(d, axis=-1) / radius) / b2
    return Lemma3Bound(a1=readonly(a1), a2=readonly(a2), a3=readonly(a3), b1=readonly(b1), b2=readonly(b2),
                       t_bound=readonly(t_bound), extent=readonly(np.abs(ev.delta_of_p(P))))


@dataclass(frozen=True, eq=False)
class NashGaps:
    """Costs of unilateral deviations from the Nash pair, against the value (3.26).

    Each deviation plays ``(1 - eps) v*(delta) + eps lam tanh(w_k)`` (``w_k`` a random vector per
    deviation; a convex combination, so the bound ``|v_j| < lam`` is kept and the deviation is
    ``O(eps lam)`` even where ``v*`` saturates) while the other player keeps its Nash policy.
    Cost over the horizon with the terminal value: ``J = int_0^T (delta'Q delta + U_p - U_e) + V*(delta(T))``.

    Attributes
    ----------
    value : (G,) array
        ``V*(delta0)``.
    gap_pursuer : (G, K) array
        ``J(pursuer deviates) - V*(delta0)``; >= 0 by (3.26).
    gap_evader : (G, K) array
        ``V*(delta0) - J(evader deviates)``; >= 0 by (3.26).
    hamiltonian_pursuer, hamiltonian_evader : (G, K) arrays
        ``int_0^T H(delta, grad V*, v_p, v_e) dt`` along each deviation; Lemma 2 gives
        ``J - V*(delta0)`` = this integral (a consistency check of the two columns above).
    horizon, eps : float
    """

    value: NDArray
    gap_pursuer: NDArray
    gap_evader: NDArray
    hamiltonian_pursuer: NDArray
    hamiltonian_evader: NDArray
    horizon: float
    eps: float


def _deviation_costs(ev: ExactValue, d0: NDArray, W: NDArray, eps: float, who: int, horizon: float,
                     dt: float) -> tuple[NDArray, NDArray]:
    """Cost ``J`` and ``int H`` of each (game, deviation) pair; ``who`` 0: pursuer deviates, 1: evader."""
    g = ev.game
    G, K, n = d0.shape[0], W.shape[0], g.n
    lam = g.lam_p if who == 0 else g.lam_e
    other = eps * lam * np.tanh(W)[None, :, :]

    def f(y: NDArray) -> NDArray:
        d = y[..., :n]
        p = ev.gradient(d)
        vp = -g.lam_p * np.tanh(p / (2.0 * g.r_p))
        ve = -g.lam_e * np.tanh(p / (2.0 * g.r_e))
        if who == 0:
            vp = (1.0 - eps) * vp + other
        else:
            ve = (1.0 - eps) * ve + other
        stage = np.sum(g.q * d * d, axis=-1) + input_cost(vp, g.lam_p, g.r_p) - input_cost(ve, g.lam_e, g.r_e)
        ham = stage + np.sum(p * (vp - ve), axis=-1)
        return np.concatenate([vp - ve, stage[..., None], ham[..., None]], axis=-1)

    y = np.zeros((G, K, n + 2))
    y[..., :n] = d0[:, None, :]
    n_steps = max(1, int(np.ceil(horizon / dt - 1e-9)))
    h = horizon / n_steps
    for _ in range(n_steps):
        y = rk4_step(f, y, h)
    return y[..., n] + ev.value(y[..., :n]), y[..., n + 1]


def nash_gaps(delta0: ArrayLike, lam_p: float, lam_e: float, Q: ArrayLike, R_p: ArrayLike, R_e: ArrayLike, *,
              rng: np.random.Generator, n_deviations: int = 4, eps: float = 0.5, horizon: float = 1.0,
              dt: float = 1e-3) -> NashGaps:
    """Check the Nash inequalities (3.26) numerically by unilateral deviations.

    ``V(pi_p*, pi_e) <= V* <= V(pi_p, pi_e*)``: the pursuer deviating can only increase the cost,
    the evader deviating can only decrease it.  The cost is taken over ``[0, horizon]`` with the
    terminal value ``V*(delta(T))`` (the IRL form 3.36), where (3.26) is exact: by Lemma 2,
    ``J - V* = int H(delta, grad V*, v_p, v_e) dt`` and, by Corollary 1, ``H >= 0`` when only the
    pursuer deviates and ``<= 0`` when only the evader does.  (On an infinite horizon the right
    inequality further needs ``V*(delta(t)) -> 0``, i.e. capture, which the seed assumes.)

    Parameters
    ----------
    delta0 : (G, n) or (n,) array_like
    lam_p, lam_e, Q, R_p, R_e
        Game parameters (Theorem 2 must hold).
    rng : numpy.random.Generator
        Draws the deviation directions ``w_k ~ N(0, I)``.
    n_deviations : int
    eps : float
        Weight of the deviation, in (0, 1].
    horizon, dt : float
        Horizon and RK4 step [s].
    """
    ev = ExactValue.of(lam_p, lam_e, Q, R_p, R_e)
    d = np.atleast_2d(np.asarray(delta0, dtype=float))
    if d.ndim != 2 or d.shape[-1] != ev.game.n or not np.all(np.isfinite(d)):
        raise ShapeError(f"delta0 must be a finite (G, {ev.game.n}) array, got shape {np.shape(delta0)}")
    if not isinstance(rng, np.random.Generator):
        raise ParameterError("rng must be a numpy.random.Generator (e.g. numpy.random.default_rng(0))")
    for name, val in (("eps", eps), ("horizon", horizon), ("dt", dt)):
        if not np.isfinite(val) or val <= 0.0:
            raise ParameterError(f"{name} must be positive and finite, got {val!r}")
    if eps > 1.0:
        raise ParameterError(f"eps must be in (0, 1] (a convex combination keeps |v_j| < lambda), got {eps!r}")
    if isinstance(n_deviations, bool) or int(n_deviations) != n_deviations or n_deviations < 1:
        raise ParameterError(f"n_deviations must be an integer >= 1, got {n_deviations!r}")
    W = rng.standard_normal((int(n_deviations), ev.game.n))
    value = ev.value(d)
    cost_p, ham_p = _deviation_costs(ev, d, W, float(eps), 0, float(horizon), float(dt))
    cost_e, ham_e = _deviation_costs(ev, d, W, float(eps), 1, float(horizon), float(dt))
    return NashGaps(value=readonly(value), gap_pursuer=readonly(cost_p - value[:, None]),
                    gap_evader=readonly(value[:, None] - cost_e), hamiltonian_pursuer=readonly(ham_p),
                    hamiltonian_evader=readonly(ham_e), horizon=float(horizon), eps=float(eps))
