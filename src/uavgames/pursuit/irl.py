"""On-policy integral reinforcement learning of the game's value: seed section 3.4, Algorithm 1.

The critic ``V(delta) = W' phi(delta)`` (3.41) is tuned online, while the game is played, by the
normalised gradient law (3.45) on the TD residual (3.42) of the integral Bellman equation (3.36); both
players fly the tanh policies (3.39) of the critic's gradient.  Seed discrepancies: seed-notes P14-P17.

**Basis** (P14).  With diagonal weights ``V = sum_j V_j(d_j)``, each ``V_j`` even: quadratic near 0,
``q |d|^3 / (3 (lam_p - lam_e)) + beta |d| / (lam_p - lam_e)`` far away (P5), with corrections that decay
like ``exp(-|p| / r)``, i.e. like ``e = exp(-kappa d^2)``, ``kappa = q / (max(r_p, r_e) (lam_p - lam_e))``
(24 / m^2 on pe-5-4).  Per axis: ``d^2, |d|^3`` (the two regimes), ``1 - e, d^2 e, |d|^3 e, d^4 e`` (the
near field under the window of the cost's own length ``1 / sqrt(kappa)``), and ``|d| (1 - e)`` where
``beta = 2 log 2 (r_p lam_p - r_e lam_e) != 0``.  ``kappa`` uses the cost weights and bounds, which
(3.39) and (3.43) use anyway, and nothing of the dynamics.  Best relative gradient fit on pe-5-4 (0-2.7 m):
this basis 0.3 %; the polynomials ``d^2, |d|^3, d^4`` 12 %, ``|d|^2 .. |d|^6`` 2.2 %.  Axes with equal
``(q_j, r_p_j, r_e_j)`` share weights (6 for pe-5-4, not 18).  Weights are learned in the coordinates of
``psi = M' phi``, whose gradients are orthonormal on ``[0, span]`` (TD regressor condition ~1e2 instead of
~1e8); they are passed and reported raw (``W_raw = M W_psi``).

**Learning law.**  Window ``[t - T, t]`` (``T`` a multiple of the RK4 step ``dt``, sliding by ``dt``):
``sigma = psi(t) - psi(t - T)``, reinforcement (3.43) ``kappa_T = C(t) - C(t - T)`` with the running cost
``C' = delta'Q delta + U_p(v_p) - U_e(v_e)`` an extra RK4 state, ``e = W' sigma + kappa_T`` (the seed's
``e_b = -e``), and (3.45) ``W' = -alpha sigma e / (1 + sigma'sigma)^2`` integrated exactly over the step
with ``sigma``, ``kappa_T`` held: ``W <- W - sigma e (1 - exp(-a h sigma'sigma)) / sigma'sigma``,
``a = alpha / (1 + sigma'sigma)^2`` (stable for every ``alpha``; forward Euler for small ``alpha h``).

**Policy improvement (3.39) to admissible critics only** (P15).  ``-V`` solves the HJI (3.19) too, and its
policies run apart.  The players use the current critic while ``dV_j / d|d_j| > MARGIN k0 |d_j|`` on
``(0, 2 span]`` (``k0`` the exact slope at 0; checked with a Lipschitz bound between grid points);
otherwise the policy moves from the last admissible critic towards the current one as far as stays
admissible (the admissible set is convex).  A game played so cannot stall: every axis closes.

**Episodes** (P16).  One game does not learn the critic.  ``episodes > 1`` restarts after each capture
or time limit: the given start first, then the evader at ``restart * |delta0|`` (uniform) in a uniformly
random direction from the pursuer's start (``rng``); weights carry over; episode ``k`` learns with
``alpha / (1 + k / tau)``; learning stops once the weights (``psi`` coordinates) change by less than
``tol`` (relative) in ``patience`` consecutive episodes.  No probing noise is added.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavgames.core.arrays import readonly
from uavgames.errors import BudgetError, GameError, NotFiniteError, ParameterError, ShapeError
from uavgames.pursuit.critic import _BISECT, CriticBasis, _as_weights, _positive, _raw_slopes, critic_gradient
from uavgames.pursuit.game import PursuitGame, log_cosh
from uavgames.pursuit.value import ExactValue
from uavgames.sim.integrate import rk4_step, whole_multiple

__all__ = ["MAX_STORED_BYTES", "IrlResult", "critic_grad_rel_error", "learn_online"]

#: Stored samples may use at most this many bytes.
MAX_STORED_BYTES = 2 ** 30


@dataclass(frozen=True, eq=False)
class IrlResult:
    """What :func:`learn_online` played and learned; the samples of all episodes, in order.

    Per sample ``(K, ...)``: ``episode``, ``t`` (time in its episode [s]), ``xi_p``, ``xi_e`` [m], ``v_p``,
    ``v_e`` (velocities played [m/s]), ``weights`` (raw critic weights after the update: the weight
    history), ``td_residual`` ``e`` (3.42) before the update and ``reinforcement`` ``kappa_T`` (3.43) of the
    window ending there (0 where none ended: ``td_mask`` false, the first ``T`` of an episode),
    ``on_critic`` (the players used the current critic; false: it was not admissible).  Only states
    outside the capture radius are stored.

    Per episode ``(E, ...)``: ``starts`` ``(xi_p0, xi_e0)``, ``captured``, ``t_capture`` (``inf`` if not),
    ``t_end``; ``episode_weights`` ``(E + 1, n_w)`` raw weights at the start and after each episode.
    ``W0``, ``W``, ``W_policy``: initial and final critic, last policy weights (raw).  ``converged``: the
    stop rule ended learning.  ``alpha`` is the first episode's learning rate.
    """

    basis: CriticBasis
    game: PursuitGame
    T: float
    dt: float
    alpha: float
    episode: NDArray
    t: NDArray
    xi_p: NDArray
    xi_e: NDArray
    v_p: NDArray
    v_e: NDArray
    weights: NDArray
    td_residual: NDArray
    reinforcement: NDArray
    td_mask: NDArray
    on_critic: NDArray
    episode_weights: NDArray
    W0: NDArray
    W: NDArray
    W_policy: NDArray
    starts: NDArray
    captured: NDArray
    t_capture: NDArray
    t_end: NDArray
    converged: bool

    @property
    def delta(self) -> NDArray:
        """Relative positions ``xi_p - xi_e`` (3.10), ``(K, n)``."""
        return self.xi_p - self.xi_e

    @property
    def n_episodes(self) -> int:
        return int(self.captured.size)

    def gradient(self, delta: ArrayLike) -> NDArray:
        """The final critic's gradient at ``delta``."""
        return critic_gradient(self.W, delta, self.basis)

    def td_rms(self, episode: int) -> float:
        """RMS TD residual of one episode divided by its RMS reinforcement (dimensionless)."""
        sel = self.td_mask & (self.episode == episode)
        if not np.any(sel):
            raise ParameterError(f"episode {episode} has no TD window (episodes 0..{self.n_episodes - 1}; an "
                                 f"episode needs at least T = {self.T} s)")
        return float(np.sqrt(np.mean(self.td_residual[sel] ** 2) / np.mean(self.reinforcement[sel] ** 2)))


#: Per-sample fields of :class:`IrlResult`, in the order ``_play`` records them.
_FIELDS = ("episode", "t", "xi_p", "xi_e", "v_p", "v_e", "weights", "td_residual", "reinforcement", "td_mask",
           "on_critic")


@dataclass
class _Learner:
    """The critic state carried from step to step and across episodes.

    :meth:`policy` and :meth:`deriv` are the hot path: the tanh policies (3.39) and ``U(v*)`` in the
    closed forms of :func:`~uavgames.pursuit.game.pursuer_policy` and
    :func:`~uavgames.pursuit.game.input_cost_at_policy` without their input checks (the game is
    validated once; ``tests/pursuit/test_irl.py`` pins them to the public functions).
    """

    basis: CriticBasis
    game: PursuitGame
    W_psi: NDArray
    W_pol: NDArray
    on: bool = True

    def __post_init__(self) -> None:
        self._set_policy(self.W_pol)

    def _set_policy(self, W_raw: NDArray) -> None:
        self.W_pol = W_raw
        self._axis_w = self.basis.axis_weights(W_raw)

    @property
    def W_raw(self) -> NDArray:
        return self.basis.transform @ self.W_psi

    def psi(self, delta: NDArray) -> NDArray:
        return self.basis.raw_values(delta) @ self.basis.transform

    def policy(self, d: NDArray) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray]:
        """``(v_p, v_e, grad, s_p, s_e)`` of the policy critic, ``s = grad / 2r``."""
        g, b = self.game, self.basis
        p = np.sum(_raw_slopes(d, b.kappa)[..., b._columns] * self._axis_w, axis=-1)
        s_p, s_e = p / (2.0 * g.r_p), p / (2.0 * g.r_e)
        return -g.lam_p * np.tanh(s_p), -g.lam_e * np.tanh(s_e), p, s_p, s_e

    def deriv(self, y: NDArray) -> NDArray:
        """``(xi_p', xi_e', running cost)`` for RK4; the policy weights are held over the step."""
        g, n = self.game, self.game.n
        d = y[:n] - y[n:2 * n]
        vp, ve, p, s_p, s_e = self.policy(d)
        u_p = np.sum(-p * vp - 2.0 * g.r_p * g.lam_p * log_cosh(s_p))
        u_e = np.sum(-p * ve - 2.0 * g.r_e * g.lam_e * log_cosh(s_e))
        return np.concatenate([vp, ve, [np.sum(g.q * d * d) + u_p - u_e]])

    def update(self, sigma: NDArray, kappa_T: float, alpha_h: float) -> float:
        """(3.45) integrated exactly over one step with ``sigma`` held, then (3.39) if admissible;
        returns ``e`` before the update."""
        e = float(self.W_psi @ sigma + kappa_T)
        ss = float(sigma @ sigma)
        if ss > 0.0:
            self.W_psi = self.W_psi - sigma * (e / ss) * -np.expm1(-alpha_h * ss / (1.0 + ss) ** 2)
        W_raw = self.W_raw
        self.on = self.basis.admissible(W_raw)
        if self.on:
            self._set_policy(W_raw)
        else:
            lo, hi = 0.0, 1.0  # the admissible set is convex: bisect the segment W_pol -> W_raw
            for _ in range(_BISECT):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if self.basis.admissible(self.W_pol + mid * (W_raw - self.W_pol)) else (lo, mid)
            if lo > 0.0:
                self._set_policy(self.W_pol + lo * (W_raw - self.W_pol))
        return e


def _play(learner: _Learner, xp0: NDArray, xe0: NDArray, m: int, dt: float, n_steps: int, radius: float,
          alpha: float, ep: int, out: dict[str, list]) -> tuple[bool, float, float]:
    """One episode until capture or the time limit; returns ``(captured, t_capture, t_end)``."""
    n = learner.game.n
    y = np.concatenate([xp0, xe0, [0.0]])
    psi_hist = [learner.psi(xp0 - xe0)]
    c_hist = [0.0]

    def record(t: float, e: float, kT: float, has_td: bool) -> None:
        vp, ve = learner.policy(y[:n] - y[n:2 * n])[:2]
        row = (ep, t, y[:n].copy(), y[n:2 * n].copy(), vp, ve, learner.W_raw, e, kT, has_td, learner.on)
        for name, value in zip(_FIELDS, row):
            out[name].append(value)

    record(0.0, 0.0, 0.0, False)
    dist = float(np.linalg.norm(xp0 - xe0))
    for k in range(1, n_steps + 1):
        y_new = rk4_step(learner.deriv, y, dt)
        if not np.all(np.isfinite(y_new)):
            raise NotFiniteError(f"the learned policies gave a non-finite state in episode {ep} at t = {k * dt:.6g} s")
        d_new = float(np.linalg.norm(y_new[:n] - y_new[n:2 * n]))
        if d_new <= radius:
            t_cap = (k - 1) * dt + dt * (dist - radius) / (dist - d_new)
            return True, t_cap, t_cap
        y, dist = y_new, d_new
        psi_hist.append(learner.psi(y[:n] - y[n:2 * n]))
        c_hist.append(float(y[-1]))
        if k >= m:
            kT = c_hist[-1] - c_hist[-1 - m]
            e = learner.update(psi_hist[-1] - psi_hist[-1 - m], kT, alpha * dt)
            record(k * dt, e, kT, True)
            del psi_hist[0], c_hist[0]
        else:
            record(k * dt, 0.0, 0.0, False)
    return False, float("inf"), n_steps * dt


def _restart(rng: np.random.Generator, xp0: NDArray, dist0: float, restart: tuple[float, float]) -> NDArray:
    """Evader start: distance uniform in ``restart * dist0``, direction uniform on the sphere."""
    u = rng.standard_normal(xp0.size)
    u /= np.linalg.norm(u)
    return xp0 - u * dist0 * rng.uniform(restart[0], restart[1])


def _check_start(game: PursuitGame, xi_p0: ArrayLike, xi_e0: ArrayLike, radius: float) -> tuple[NDArray, NDArray]:
    xp, xe = (np.asarray(a, dtype=float) for a in (xi_p0, xi_e0))
    if xp.shape != (game.n,) or xe.shape != (game.n,):
        raise ShapeError(f"xi_p0 and xi_e0 must have shape ({game.n},), got {xp.shape} and {xe.shape}")
    if not (np.all(np.isfinite(xp)) and np.all(np.isfinite(xe))):
        raise NotFiniteError("xi_p0 / xi_e0 contain NaN or infinity; pass finite positions [m]")
    if np.linalg.norm(xp - xe) <= radius:
        raise GameError(f"the game starts captured: |delta0| = {np.linalg.norm(xp - xe):.6g} m <= r_p + r_e = "
                        f"{radius:.6g} m; start the players farther apart")
    return xp, xe


def _check_schedule(episodes: int, restart: tuple[float, float], tau: float, tol: float, patience: int,
                    rng: np.random.Generator | None, dist0: float, radius: float) -> tuple[float, float]:
    for name, val in (("episodes", episodes), ("patience", patience)):
        if isinstance(val, bool) or not isinstance(val, (int, np.integer)) or val < 1:
            raise ParameterError(f"{name} must be an integer >= 1, got {val!r}")
    _positive(tau, "tau")  # inf is refused by _positive; use a large tau for a constant rate
    _positive(tol, "tol")
    lo, hi = (float(r) for r in restart)
    if not (np.isfinite(lo) and np.isfinite(hi)):
        raise NotFiniteError(f"restart must be finite, got {restart!r}")
    if not 0.0 < lo <= hi or lo * dist0 <= radius:
        raise ParameterError(f"restart = {restart!r} must satisfy 0 < lo <= hi and lo |delta0| > r_p + r_e "
                             f"({lo * dist0:.4g} m vs {radius:.4g} m)")
    if episodes > 1 and not isinstance(rng, np.random.Generator):
        raise ParameterError("episodes > 1 restarts from random starts: pass rng = numpy.random.default_rng(seed)")
    return lo, hi


def learn_online(game: PursuitGame, xi_p0: ArrayLike, xi_e0: ArrayLike, *, T: float, dt: float, t_final: float,
                 capture_radius: float, alpha: float, W0: ArrayLike | None = None, basis: CriticBasis | None = None,
                 episodes: int = 1, rng: np.random.Generator | None = None,
                 restart: tuple[float, float] = (0.5, 1.0), tau: float = 10.0, tol: float = 3e-5,
                 patience: int = 3) -> IrlResult:
    """Algorithm 1: learn the critic online while the game is played (module docstring).

    Parameters
    ----------
    game : PursuitGame
        Theorem 2 must hold (:class:`~uavgames.errors.GameError` otherwise).
    xi_p0, xi_e0 : (n,) array_like
        Start positions of the first episode [m].
    T : float
        Reinforcement interval (3.43) [s], a whole multiple of ``dt``.
    dt : float
        RK4 step [s]; the TD window slides by ``dt``.
    t_final : float
        Time limit of each episode [s].
    capture_radius : float
        ``r_p + r_e`` [m]; an episode ends at capture.
    alpha : float
        Learning rate of (3.45) in the first episode.
    W0 : (n_w,) array_like, optional
        Raw initial critic weights (admissible); default ``V0 = |delta|^2``.
    basis : CriticBasis, optional
        Default ``CriticBasis.for_game(game, span=restart[1] |delta0|)``.
    episodes : int
        Maximum number of games; > 1 needs ``rng``.
    rng : numpy.random.Generator, optional
        Draws the restarts.
    restart : (lo, hi)
        Restart distances, as fractions of ``|delta0|``.
    tau : float
        Episode ``k`` learns with ``alpha / (1 + k / tau)``.
    tol, patience : float, int
        Stop once the weights (orthonormal coordinates) change by less than ``tol`` relative over
        ``patience`` consecutive episodes.

    Raises
    ------
    ParameterError, NotFiniteError, ShapeError, RateError, GameError, BudgetError
    """
    dt, T, t_final = _positive(dt, "dt"), _positive(T, "T"), _positive(t_final, "t_final")
    alpha, radius = _positive(alpha, "alpha"), _positive(capture_radius, "capture_radius")
    m = whole_multiple(T, dt, "T", "dt")
    xp0, xe0 = _check_start(game, xi_p0, xi_e0, radius)
    dist0 = float(np.linalg.norm(xp0 - xe0))
    lo, hi = _check_schedule(episodes, restart, tau, tol, patience, rng, dist0, radius)
    basis = CriticBasis.for_game(game, hi * dist0) if basis is None else basis
    if not isinstance(basis, CriticBasis) or basis.n != game.n:
        raise ParameterError(f"basis must be a CriticBasis for {game.n} axes, got {basis!r}")
    if W0 is None:
        if "d^2" not in basis.functions:
            raise ParameterError(f"the default W0 (V0 = |delta|^2) needs 'd^2' in the basis {basis.functions}; pass W0")
        w0 = np.zeros(basis.n_weights)
        w0[basis.functions.index("d^2")::basis.n_functions] = 1.0
    else:
        w0 = _as_weights(W0, basis, "W0")
    if not basis.admissible(w0):
        raise ParameterError("W0 is not admissible: its policies (3.39) do not close on every axis "
                             "(dV_j/d|d_j| <= 0 somewhere on (0, 2 span]); start from e.g. V0 = |delta|^2 (W0=None)")
    n_steps = max(1, int(np.ceil(t_final / dt - 1e-9)))
    row_bytes = 8 * (4 * game.n + basis.n_weights + 6)
    if episodes * (n_steps + 1) * row_bytes > MAX_STORED_BYTES:
        raise BudgetError(f"{episodes} episodes x {n_steps + 1} samples need "
                          f"{episodes * (n_steps + 1) * row_bytes / 2**30:.2f} GiB (budget "
                          f"{MAX_STORED_BYTES / 2**30:.0f} GiB); lower episodes or t_final, or raise dt")
    learner = _Learner(basis, game, np.linalg.solve(basis.transform, w0), w0.copy())
    out: dict[str, list] = {name: [] for name in _FIELDS}
    starts, caps, t_caps, t_ends, ep_w = [], [], [], [], [w0.copy()]
    quiet, converged = 0, False
    xe = xe0
    for ep in range(episodes):
        if ep > 0:
            xe = _restart(rng, xp0, dist0, (lo, hi))
        w_start = learner.W_psi.copy()
        cap, t_cap, t_end = _play(learner, xp0, xe, m, dt, n_steps, radius, alpha / (1.0 + ep / tau), ep, out)
        starts.append((xp0, xe)), caps.append(cap), t_caps.append(t_cap), t_ends.append(t_end)
        ep_w.append(learner.W_raw)
        change = np.linalg.norm(learner.W_psi - w_start) / max(np.linalg.norm(learner.W_psi), 1e-300)
        quiet = quiet + 1 if change < tol else 0
        if quiet >= patience:
            converged = True
            break
    return _result(learner, out, game, basis, T, dt, alpha, w0, ep_w, starts, caps, t_caps, t_ends, converged)


def _result(learner, out, game, basis, T, dt, alpha, w0, ep_w, starts, caps, t_caps, t_ends,
            converged) -> IrlResult:
    dtypes = {"episode": int, "td_mask": bool, "on_critic": bool}
    samples = {name: readonly(out[name], dtypes.get(name, np.float64)) for name in _FIELDS}
    return IrlResult(basis=basis, game=game, T=T, dt=dt, alpha=alpha, **samples, episode_weights=readonly(ep_w),
                     W0=readonly(w0), W=readonly(learner.W_raw), W_policy=readonly(learner.W_pol),
                     starts=readonly(starts), captured=readonly(caps, bool), t_capture=readonly(t_caps),
                     t_end=readonly(t_ends), converged=converged)


def critic_grad_rel_error(result: IrlResult, exact: ExactValue, capture_radius: float, *,
                          episode: int | None = None) -> float:
    """``max |grad V_learned - grad V_exact| / |grad V_exact|`` over the states visited (all episodes, or
    one), with the final weights, leaving out ``|delta| < capture_radius``.

    Raises
    ------
    ParameterError
        No visited state lies outside the capture radius, or ``exact`` is of another game.
    """
    radius = _positive(capture_radius, "capture_radius")
    g, h = result.game, exact.game
    if g.n != h.n or not all(np.array_equal(a, b) for a, b in ((g.q, h.q), (g.r_p, h.r_p), (g.r_e, h.r_e))) \
            or (g.lam_p, g.lam_e) != (h.lam_p, h.lam_e):
        raise ParameterError("exact is the value of another game than the one learned")
    d = result.delta
    keep = np.linalg.norm(d, axis=-1) >= radius
    if episode is not None:
        keep &= result.episode == episode
    if not np.any(keep):
        raise ParameterError(f"no visited state with |delta| >= {radius} m{'' if episode is None else f' in episode {episode}'}")
    ge = exact.gradient(d[keep])
    err = np.linalg.norm(result.gradient(d[keep]) - ge, axis=-1) / np.linalg.norm(ge, axis=-1)
    return float(np.max(err))
