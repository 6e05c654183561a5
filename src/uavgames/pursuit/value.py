"""The exact value of the pursuit-evasion game (3.11), (3.19) with diagonal weights.

With diagonal ``Q``, ``R_p``, ``R_e`` the game separates by axis.  Per axis, with
``p = dV/d delta`` and the Nash policies (3.17)-(3.18) substituted, the HJI (3.19) is

    q delta^2 = G(p) = 2 r_p lam_p log cosh(p / (2 r_p)) - 2 r_e lam_e log cosh(p / (2 r_e)),

because ``U_p(v_p*) + p v_p* = -2 r_p lam_p log cosh(p / 2 r_p)`` and
``-U_e(v_e*) - p v_e* = +2 r_e lam_e log cosh(p / 2 r_e)``.  ``G`` is even, ``G(0) = 0``,
``G'(p) = lam_p tanh(p / 2 r_p) - lam_e tanh(p / 2 r_e)`` (the closing speed: along the Nash
play ``delta' = -G'(p)``), ``G(p) ~ (lam_p/r_p - lam_e/r_e) p^2 / 4`` at 0 and
``G(p) ~ (lam_p - lam_e)|p|`` at infinity.

**When the value exists** (seed-notes P3): ``p -> q delta^2`` is a smooth odd bijection, so
that ``V`` is smooth, positive definite and radially unbounded, if and only if on every axis

* ``lam_p > lam_e`` (else ``G`` is bounded above: no root once ``q delta^2 > max G``), and
* ``lam_p / r_p > lam_e / r_e`` (else ``G < 0`` near 0, the gradient jumps at the origin;
  equality gives a C^1 but not C^2 value with ``V ~ |delta|^{3/2}``).

Then ``G' > 0`` on ``p > 0`` (``tanh(ap)/tanh(bp)`` is monotone between ``a/b`` and 1).
Theorem 2's ``r_e >= r_p`` is sufficient, not necessary.

**How it is solved.** ``p(delta)``: closed form ``p = 2 r acosh(exp(q delta^2 / (2 r (lam_p -
lam_e))))`` on axes with ``r_p == r_e``; otherwise a vectorised safeguarded Newton iteration on
``G(p) = q delta^2`` inside a bracket (bisection whenever Newton leaves it), converged to a few
ulps.  ``V``: integration by parts of ``V = int_0^delta p``,

    V_j = |delta| |p| - q^{-1/2} int_0^{|p|} sqrt(G(pi)) dpi,

with the integral by composite 16-point Gauss-Legendre on panels narrower than the distance of
the integrand's complex singularities, up to ``pi* = 40 max(r_p, r_e)``; beyond ``pi*``,
``G(pi) = (lam_p - lam_e) pi - 2 log 2 (r_p lam_p - r_e lam_e)`` to within ``e^-40`` and the
integral is exact.  Accuracy: ~1e-15 relative (tested against ``scipy.integrate.quad``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavgames.core.arrays import readonly
from uavgames.errors import ConvergenceError, GameError, NotFiniteError
from uavgames.pursuit._root import newton_roots, newton_starts
from uavgames.pursuit.game import PursuitGame, log_cosh

__all__ = [
    "ExactValue",
    "Theorem2Conditions",
    "closing_speed",
    "exact_value",
    "exact_value_gradient",
    "hji_scalar",
    "nash_policies",
    "nash_velocities",
    "theorem2_conditions",
]

Policy = Callable[[NDArray], NDArray]

_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(16)
#: Beyond TAIL_SCALE * max(r_p, r_e) the exponential terms of G are below e^-40.
_TAIL_SCALE = 40.0
_MAX_NEWTON = 200


@dataclass(frozen=True, eq=False)
class Theorem2Conditions:
    """Which conditions of Theorem 2 (and of the exact value) hold, per axis.

    Attributes
    ----------
    speed : bool
        ``lam_p > lam_e`` (Theorem 2's first condition; necessary).
    seed_weights : (n,) bool array
        ``r_e >= r_p`` (Theorem 2's second condition; sufficient, not necessary).
    value_weights : (n,) bool array
        ``lam_p / r_p > lam_e / r_e`` (necessary and, with ``speed``, sufficient for a smooth value).
    holds : bool
        ``speed`` and every ``value_weights``: the value exists and capture follows.
    seed_holds : bool
        ``speed`` and every ``seed_weights``: the seed's statement applies.
    message : str
        Which condition fails and what to change ("" when ``holds``).
    """

    speed: bool
    seed_weights: NDArray
    value_weights: NDArray
    holds: bool
    seed_holds: bool
    message: str

    def require(self) -> None:
        """Raise :class:`~uavgames.errors.GameError` with :attr:`message` unless :attr:`holds`."""
        if not self.holds:
            raise GameError(self.message)


def _conditions(game: PursuitGame) -> Theorem2Conditions:
    speed = game.lam_p > game.lam_e
    seed_w = game.r_e >= game.r_p
    ratio_p, ratio_e = game.lam_p / game.r_p, game.lam_e / game.r_e
    value_w = ratio_p > ratio_e
    problems = []
    if not speed:
        problems.append(
            f"lambda_p = {game.lam_p:g} <= lambda_e = {game.lam_e:g}: the pursuer must be faster. Then G(p) is "
            f"bounded above, the scalar HJI q delta^2 = G(p) has no root for large q delta^2, the game has no "
            f"finite value far from the evader and no capture; choose lambda_p > lambda_e")
    bad = np.flatnonzero(~value_w)
    if bad.size:
        axes = ", ".join(f"axis {j}: lambda_p/r_p = {ratio_p[j]:.6g} <= lambda_e/r_e = {ratio_e[j]:.6g}"
                         for j in bad)
        problems.append(
            f"{axes}. Then G(p) <= 0 near p = 0 (G ~ (lambda_p/r_p - lambda_e/r_e) p^2 / 4), so the gradient of "
            f"the value is not continuous (or, with equality, not differentiable twice) at delta = 0. Theorem 2's "
            f"r_e >= r_p is sufficient; what is needed is r_e / r_p > lambda_e / lambda_p")
    message = "" if not problems else "Theorem 2 fails: " + "; ".join(problems)
    return Theorem2Conditions(speed=bool(speed), seed_weights=readonly(seed_w, bool),
                              value_weights=readonly(value_w, bool), holds=not problems,
                              seed_holds=bool(speed and np.all(seed_w)), message=message)


def theorem2_conditions(lam_p: float, lam_e: float, Q: ArrayLike, R_p: ArrayLike,
                        R_e: ArrayLike) -> Theorem2Conditions:
    """Evaluate Theorem 2's conditions and the exact ones (see module docstring); never raises GameError."""
    return _conditions(PursuitGame.from_weights(lam_p, lam_e, Q, R_p, R_e))


def hji_scalar(p: ArrayLike, lam_p: float, lam_e: float, r_p: ArrayLike, r_e: ArrayLike) -> NDArray:
    """Right side of the per-axis HJI ``q delta^2 = G(p)`` (3.19 with 3.17-3.18 eliminated).

    ``G(p) = 2 r_p lam_p log cosh(p / 2 r_p) - 2 r_e lam_e log cosh(p / 2 r_e)``; ``r_p``, ``r_e``
    broadcast against ``p``.
    """
    p = np.asarray(p, dtype=float)
    r_p, r_e = np.asarray(r_p, dtype=float), np.asarray(r_e, dtype=float)
    return 2.0 * r_p * lam_p * log_cosh(p / (2.0 * r_p)) - 2.0 * r_e * lam_e * log_cosh(p / (2.0 * r_e))


def closing_speed(p: ArrayLike, lam_p: float, lam_e: float, r_p: ArrayLike, r_e: ArrayLike) -> NDArray:
    """``G'(p) = lam_p tanh(p / 2 r_p) - lam_e tanh(p / 2 r_e) = -(v_p* - v_e*)`` per axis."""
    p = np.asarray(p, dtype=float)
    return lam_p * np.tanh(p / (2.0 * np.asarray(r_p))) - lam_e * np.tanh(p / (2.0 * np.asarray(r_e)))


def _inverse_log_cosh(y: NDArray) -> NDArray:
    """``x >= 0`` with ``log cosh x = y`` (``y >= 0``), stable for small and large ``y``."""
    return y + np.log1p(np.sqrt(-np.expm1(-2.0 * y)))


def _panels(game: PursuitGame, j: int) -> tuple[float, NDArray]:
    """Panel width and cumulative ``int_0^{k h} sqrt(G)`` for axis ``j`` (k = 0..N)."""
    rp, re = float(game.r_p[j]), float(game.r_e[j])
    A, B = game.lam_p / rp, game.lam_e / re
    c2, c4 = (A - B) / 4.0, (A / rp ** 2 - B / re ** 2) / 96.0
    dist = min(np.pi * rp, np.pi * re, np.sqrt(c2 / abs(c4)) if c4 != 0.0 else np.inf)
    tail = _TAIL_SCALE * max(rp, re)
    n_pan = int(np.ceil(tail / (0.5 * dist)))
    h = tail / n_pan
    left = h * np.arange(n_pan)
    nodes = left[:, None] + 0.5 * h * (_GL_NODES + 1.0)
    g = hji_scalar(nodes, game.lam_p, game.lam_e, rp, re)
    per_panel = 0.5 * h * (np.sqrt(np.maximum(g, 0.0)) @ _GL_WEIGHTS)
    return h, np.concatenate([[0.0], np.cumsum(per_panel)])


@dataclass(frozen=True, eq=False)
class ExactValue:
    """The exact value of a game whose Theorem-2 conditions hold: build with :meth:`of`.

    All methods take ``(..., n)`` arrays and are pure.

    Attributes
    ----------
    game : PursuitGame
    conditions : Theorem2Conditions
    """

    game: PursuitGame
    conditions: Theorem2Conditions
    _panel_h: tuple[float, ...]
    _panel_cum: tuple[NDArray, ...]

    @classmethod
    def of(cls, lam_p: float, lam_e: float, Q: ArrayLike, R_p: ArrayLike, R_e: ArrayLike) -> ExactValue:
        """Validate, check Theorem 2 (:class:`~uavgames.errors.GameError` if it fails) and build."""
        return cls.of_game(PursuitGame.from_weights(lam_p, lam_e, Q, R_p, R_e))

    @classmethod
    def of_game(cls, game: PursuitGame) -> ExactValue:
        """As :meth:`of`, from a validated :class:`PursuitGame`."""
        cond = _conditions(game)
        cond.require()
        panels = [_panels(game, j) for j in range(game.n)]
        return cls(game, cond, tuple(h for h, _ in panels), tuple(readonly(c) for _, c in panels))

    # -- per-axis scalar functions ------------------------------------------------------------
    def G(self, p: ArrayLike) -> NDArray:
        """``G(p)`` per axis, ``p`` of shape ``(..., n)``."""
        return hji_scalar(p, self.game.lam_p, self.game.lam_e, self.game.r_p, self.game.r_e)

    def G_prime(self, p: ArrayLike) -> NDArray:
        """``G'(p)`` per axis (the closing speed)."""
        return closing_speed(p, self.game.lam_p, self.game.lam_e, self.game.r_p, self.game.r_e)

    def _delta(self, delta: ArrayLike) -> NDArray:
        d = np.asarray(delta, dtype=float)
        if not np.all(np.isfinite(d)):
            raise NotFiniteError("delta contains NaN or infinity; pass finite relative positions")
        self.game.check_vectors(d, names=("delta",))
        return d

    def _abs_p(self, c: NDArray) -> NDArray:
        """``|p| >= 0`` with ``G(|p|) = c`` for ``c = q delta^2 >= 0``."""
        g = self.game
        out = np.zeros_like(c)
        rp, re = np.broadcast_to(g.r_p, c.shape), np.broadcast_to(g.r_e, c.shape)
        equal = rp == re
        if equal.any():
            out = np.where(equal, 2.0 * rp * _inverse_log_cosh(c / (2.0 * rp * (g.lam_p - g.lam_e))), 0.0)
        todo = ~equal & (c > 0.0)
        if todo.any():
            out[todo] = _newton_root(c[todo], g.lam_p, g.lam_e, rp[todo], re[todo])
        return out

    def gradient(self, delta: ArrayLike) -> NDArray:
        """``grad V(delta)``, same shape as ``delta`` (odd in each component)."""
        d = self._delta(delta)
        with np.errstate(over="ignore"):
            c = self.game.q * d * d
        if not np.all(np.isfinite(c)):
            raise NotFiniteError(f"q delta^2 overflows for |delta| up to {np.max(np.abs(d)):.3g} m; "
                                 "rescale the problem")
        return np.sign(d) * self._abs_p(c)

    def delta_of_p(self, p: ArrayLike) -> NDArray:
        """Inverse of :meth:`gradient`: ``delta = sign(p) sqrt(G(p) / q)`` (closed form)."""
        p = np.asarray(p, dtype=float)
        return np.sign(p) * np.sqrt(np.maximum(self.G(p), 0.0) / self.game.q)

    def axis_values_of_p(self, p: ArrayLike) -> NDArray:
        """``V_j`` at the point whose gradient is ``p`` (``(..., n)``), by the quadrature above."""
        P = np.abs(np.asarray(p, dtype=float))
        g = self.game
        out = np.empty_like(P)
        for j in range(g.n):
            integral = self._sqrt_g_integral(P[..., j], j)
            s = np.sqrt(np.maximum(self.G(P)[..., j], 0.0) / g.q[j])
            out[..., j] = s * P[..., j] - integral / np.sqrt(g.q[j])
        return np.maximum(out, 0.0)

    def _sqrt_g_integral(self, P: NDArray, j: int) -> NDArray:
        """``int_0^P sqrt(G_j)`` for ``P >= 0`` (composite Gauss-Legendre + exact tail)."""
        g = self.game
        rp, re = float(g.r_p[j]), float(g.r_e[j])
        h, cum = self._panel_h[j], self._panel_cum[j]
        n_pan = cum.size - 1
        tail = h * n_pan
        inside = P < tail
        Pi = np.where(inside, P, 0.0)
        k = np.minimum(np.floor(Pi / h).astype(int), n_pan - 1)
        left = k * h
        half = 0.5 * (Pi - left)
        nodes = left[..., None] + half[..., None] * (_GL_NODES + 1.0)
        gv = hji_scalar(nodes, g.lam_p, g.lam_e, rp, re)
        partial = half * (np.sqrt(np.maximum(gv, 0.0)) @ _GL_WEIGHTS)
        alpha = g.lam_p - g.lam_e
        g_tail = float(hji_scalar(tail, g.lam_p, g.lam_e, rp, re))
        g_P = hji_scalar(np.where(inside, tail, P), g.lam_p, g.lam_e, rp, re)
        beyond = cum[-1] + (2.0 / (3.0 * alpha)) * (g_P ** 1.5 - g_tail ** 1.5)
        return np.where(inside, cum[k] + partial, beyond)

    def axis_values(self, delta: ArrayLike) -> NDArray:
        """Per-axis values ``V_j(delta_j)``, ``V = sum_j V_j``; shape of ``delta``."""
        return self.axis_values_of_p(self.gradient(delta))

    def value(self, delta: ArrayLike) -> NDArray:
        """``V(delta)`` (3.11) at the Nash play, shape ``delta.shape[:-1]``."""
        return np.sum(self.axis_values(delta), axis=-1)

    def velocities(self, delta: ArrayLike) -> tuple[NDArray, NDArray]:
        """Nash velocities ``(v_p*, v_e*)`` (3.17)-(3.18) at the exact gradient."""
        p = self.gradient(delta)
        g = self.game
        return -g.lam_p * np.tanh(p / (2.0 * g.r_p)), -g.lam_e * np.tanh(p / (2.0 * g.r_e))

    def policies(self) -> tuple[Policy, Policy]:
        """The Nash policies as callables ``delta (..., n) -> v (..., n)`` for the simulators."""
        return (lambda d: self.velocities(d)[0]), (lambda d: self.velocities(d)[1])


def _flat(x, shape) -> NDArray:
    """``x`` broadcast to ``shape`` as a contiguous 1-D float array (the compiled kernels' argument)."""
    a = np.asarray(x, dtype=float)
    return np.ascontiguousarray(a if a.shape == shape else np.broadcast_to(a, shape)).ravel()


def _newton_start(c: NDArray, lam_p: float, lam_e: float, rp: NDArray, re: NDArray) -> NDArray:
    """The start of :func:`_newton_root`: whichever of ``sqrt(c / c2)`` and ``(c - beta) / (lam_p - lam_e)``
    (the roots of the small- and the large-``p`` asymptotes ``c2 p^2`` and ``(lam_p - lam_e) p + beta`` of
    ``G``, from ``log cosh x ~ x^2 / 2`` and ``~ |x| - log 2``) has the smaller residual ``|G - c|``
    (compiled: :func:`uavgames.pursuit._root.newton_start`)."""
    c = np.asarray(c, dtype=float)
    out = np.empty(c.size)
    newton_starts(_flat(c, c.shape), float(lam_p), float(lam_e), _flat(rp, c.shape), _flat(re, c.shape), out)
    return out.reshape(c.shape)


def _newton_root(c: NDArray, lam_p: float, lam_e: float, rp: NDArray, re: NDArray,
                 p0: NDArray | None = None) -> NDArray:
    """Safeguarded Newton for ``G(p) = c > 0``, ``p > 0`` (``G`` increasing there), element by element
    (compiled: :func:`uavgames.pursuit._root.newton_roots`; ``rp``, ``re``, ``p0`` broadcast to ``c``).

    Starts from :func:`_newton_start` (or ``p0 > 0``, for tests of the safeguard), keeps a bracket
    ``G(lo) < c <= G(hi)`` (doubling ``hi`` until ``G(hi) >= c``) and bisects whenever a Newton step
    leaves it; stops at the rounding level of ``G`` (a few ulps in ``p``: ``|G - c| <= 16 eps (c +
    term_p)``, a step below ``4 eps p`` or a bracket below ``4 eps hi``), at most :data:`_MAX_NEWTON`
    steps.  From that start it takes at most 7 steps and never leaves the bracket (measured over ``c``
    in ``[1e-12, 1e8]`` and 308 games: the bisection is a safeguard that start never needs; the start
    ``max`` of the two, used before, halved a far start for up to 25 steps when ``c`` is small and
    ``beta < 0``).
    """
    c = np.asarray(c, dtype=float)
    p0 = np.zeros(c.shape) if p0 is None else p0
    out = np.empty(c.size)
    failed = newton_roots(_flat(c, c.shape), float(lam_p), float(lam_e), _flat(rp, c.shape), _flat(re, c.shape),
                          _flat(p0, c.shape), int(_MAX_NEWTON), out)
    if failed:
        raise ConvergenceError(f"the scalar HJI root did not converge in {_MAX_NEWTON} safeguarded Newton steps "
                               f"(largest q delta^2 = {np.max(c):.6g}); this is a bug, please report it")
    return out.reshape(c.shape)


def exact_value_gradient(delta: ArrayLike, lam_p: float, lam_e: float, Q: ArrayLike, R_p: ArrayLike,
                         R_e: ArrayLike) -> NDArray:
    """Exact ``grad V`` of the game (3.11)/(3.19), same shape as ``delta``.

    Parameters
    ----------
    delta : (..., n) array_like
        Relative position ``xi_p - xi_e`` (3.10).
    lam_p, lam_e : float
        Velocity bounds (``lam_p > lam_e``).
    Q, R_p, R_e : (n,) or diagonal (n, n) array_like
        Positive weights with ``lam_p / r_p > lam_e / r_e`` on every axis.

    Raises
    ------
    GameError
        A condition of Theorem 2 fails (see :class:`Theorem2Conditions`).
    """
    return ExactValue.of(lam_p, lam_e, Q, R_p, R_e).gradient(delta)


def exact_value(delta: ArrayLike, lam_p: float, lam_e: float, Q: ArrayLike, R_p: ArrayLike,
                R_e: ArrayLike) -> NDArray:
    """Exact ``V(delta)`` (3.11) at the Nash play, shape ``delta.shape[:-1]``.

    Integration of ``p`` along each axis by parts; the remaining integral of ``sqrt(G)`` by
    composite Gauss-Legendre quadrature with an exact tail (module docstring), ~1e-15 relative.
    """
    return ExactValue.of(lam_p, lam_e, Q, R_p, R_e).value(delta)


def nash_velocities(delta: ArrayLike, lam_p: float, lam_e: float, Q: ArrayLike, R_p: ArrayLike,
                    R_e: ArrayLike) -> tuple[NDArray, NDArray]:
    """Nash velocities ``(v_p*, v_e*)`` (3.17)-(3.18) at the exact gradient, each shaped like ``delta``."""
    return ExactValue.of(lam_p, lam_e, Q, R_p, R_e).velocities(delta)


def nash_policies(lam_p: float, lam_e: float, Q: ArrayLike, R_p: ArrayLike,
                  R_e: ArrayLike) -> tuple[Policy, Policy]:
    """Callables ``delta -> v_p*`` and ``delta -> v_e*`` for :func:`~uavgames.pursuit.kinematic.simulate_kinematic`."""
    return ExactValue.of(lam_p, lam_e, Q, R_p, R_e).policies()
