"""The critic of chapter 3's Algorithm 1: the basis ``phi`` (per axis ``d^2, |d|^3`` and the
Gaussian-weighted switch terms, module :mod:`uavgames.pursuit.irl` explains the choice), its
admissibility check, and ``V = W' phi(delta)`` with its gradient."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavgames.core.arrays import readonly
from uavgames.errors import NotFiniteError, ParameterError, ShapeError
from uavgames.pursuit.game import PursuitGame
from uavgames.pursuit.value import theorem2_conditions

__all__ = ["BASIS_FUNCTIONS", "DEFAULT_FUNCTIONS", "CriticBasis", "critic_gradient", "critic_value"]

#: The per-axis functions of the critic basis, ``e = exp(-kappa d^2)``.
BASIS_FUNCTIONS = ("d^2", "|d|^3", "1 - e", "d^2 e", "|d|^3 e", "d^4 e", "|d| (1 - e)")
#: The default: all but the last, which is added where the far field has a ``|d|`` term (``beta != 0``).
DEFAULT_FUNCTIONS = BASIS_FUNCTIONS[:6]
_GRID = 256
_CHECK = 2048
#: An admissible critic's slope is at least this fraction of the exact one near 0 (times |d|).
_MARGIN = 0.05
_BISECT = 8


def _raw_values(d: NDArray, kappa: NDArray) -> NDArray:
    """Values of the seven functions of :data:`BASIS_FUNCTIONS`, ``(..., n, 7)``."""
    a = np.abs(d)
    a2 = d * d
    e = np.exp(-kappa * a2)
    f = np.empty(d.shape + (7,))
    f[..., 0] = a2
    f[..., 1] = a2 * a
    f[..., 2] = -np.expm1(-kappa * a2)
    f[..., 3] = a2 * e
    f[..., 4] = f[..., 1] * e
    f[..., 5] = a2 * f[..., 3]
    f[..., 6] = a * f[..., 2]
    return f


def _raw_slopes(d: NDArray, kappa: NDArray) -> NDArray:
    """``d/dd`` of the seven functions, ``(..., n, 7)``."""
    a = np.abs(d)
    a2 = d * d
    e = np.exp(-kappa * a2)
    de = d * e
    two_k = 2.0 * kappa * a2
    fp = np.empty(d.shape + (7,))
    fp[..., 0] = 2.0 * d
    fp[..., 1] = 3.0 * a * d
    fp[..., 2] = 2.0 * kappa * de
    fp[..., 3] = de * (2.0 - two_k)
    fp[..., 4] = a * de * (3.0 - two_k)
    fp[..., 5] = a2 * de * (4.0 - two_k)
    fp[..., 6] = np.sign(d) * (-np.expm1(-kappa * a2) + two_k * e)
    return fp


@dataclass(frozen=True, eq=False)
class _SlopeCheck:
    """Admissibility of one group: ``g(s) = dV_j/ds - MARGIN k0 s > 0`` on ``(0, 2 span]``.

    ``g`` is evaluated on a geometric grid (ratio ~1.005 from ``1e-4 span``); between two grid points
    ``g >= (g_i + g_i+1) / 2 - L_i h_i / 2`` with ``L_i = sum_k |w_k| max |f_k''| + MARGIN k0`` on the
    interval (``f_k''`` sampled 8 times per interval, times 1.5), so a dip between grid points cannot
    pass.  Below the grid, ``dV_j/ds ~ s sum_k w_k f_k''(0)`` must exceed ``MARGIN k0 s`` too.
    """

    slopes: NDArray  # (N, k) f_k'(s_i)
    floor: NDArray  # (N,) MARGIN k0 s_i
    half_h: NDArray  # (N - 1,)
    curv: NDArray  # (N - 1, k) bound of |f_k''| per interval
    curv0: NDArray  # (k,) f_k''(0)
    floor_slope: float  # MARGIN k0

    @classmethod
    def build(cls, span: float, kappa: float, cols: NDArray, k0: float) -> _SlopeCheck:
        s = np.geomspace(1e-4 * span, 2.0 * span, _CHECK)
        fine = np.geomspace(s[0], s[-1], 8 * (_CHECK - 1) + 1)
        fp = _raw_slopes(fine, kappa)[:, cols]
        fpp = np.abs(np.diff(fp, axis=0) / np.diff(fine)[:, None]).reshape(_CHECK - 1, 8, cols.size).max(axis=1)
        curv0 = np.array([2.0, 0.0, 2.0 * kappa, 2.0, 0.0, 0.0, 0.0])[cols]
        return cls(readonly(_raw_slopes(s, kappa)[:, cols]), readonly(_MARGIN * k0 * s), readonly(0.5 * np.diff(s)),
                   readonly(1.5 * fpp), readonly(curv0), _MARGIN * k0)

    def holds(self, w: NDArray) -> bool:
        if float(self.curv0 @ w) <= self.floor_slope:
            return False
        g = self.slopes @ w - self.floor
        lip = self.curv @ np.abs(w) + self.floor_slope
        return bool(np.all(0.5 * (g[:-1] + g[1:]) > lip * self.half_h))


@dataclass(frozen=True, eq=False)
class CriticBasis:
    """The critic basis ``phi`` (module docstring): the chosen functions for each group of tied axes.

    Attributes
    ----------
    kappa : (n,) array
        Window rate per axis [1/m^2].
    group_of_axis : (n,) int array
        Which weight group each axis uses.
    n_groups : int
    span : float
        Range ``[0, span]`` [m] on which the gradients of the functions are orthonormalised;
        admissibility is checked on ``(0, 2 span]``.
    functions : tuple of str
        Names from :data:`BASIS_FUNCTIONS`, per group.
    transform : (n_w, n_w) array
        ``M``: raw weights ``W_raw = M W_psi``, ``psi = M' phi`` (block diagonal by group).
    """

    kappa: NDArray
    group_of_axis: NDArray
    n_groups: int
    span: float
    functions: tuple[str, ...]
    transform: NDArray
    _columns: NDArray
    _checks: tuple[_SlopeCheck, ...]

    @classmethod
    def for_game(cls, game: PursuitGame, span: float, *, tie_axes: bool = True,
                 functions: tuple[str, ...] | None = None) -> CriticBasis:
        """Basis for ``game``; ``span`` [m] about the largest ``|delta_j|`` the games will visit;
        ``functions`` a subset of :data:`BASIS_FUNCTIONS` (default :data:`DEFAULT_FUNCTIONS`, plus
        ``|d| (1 - e)`` when ``r_p lam_p != r_e lam_e`` on some axis); ``tie_axes`` shares the weights
        of axes with equal ``(q_j, r_p_j, r_e_j)``."""
        span = _positive(span, "span")
        if functions is None:
            rl_p, rl_e = game.r_p * game.lam_p, game.r_e * game.lam_e
            beta = bool(np.any(np.abs(rl_p - rl_e) > 1e-12 * (rl_p + rl_e)))
            functions = DEFAULT_FUNCTIONS + (BASIS_FUNCTIONS[6],) if beta else DEFAULT_FUNCTIONS
        functions = tuple(functions)
        unknown = [f for f in functions if f not in BASIS_FUNCTIONS]
        if unknown or not functions or len(set(functions)) != len(functions):
            raise ParameterError(f"functions must be distinct names from {BASIS_FUNCTIONS}, got {functions!r}")
        cols = np.array([BASIS_FUNCTIONS.index(f) for f in functions], dtype=int)
        k = cols.size
        theorem2_conditions(game.lam_p, game.lam_e, game.q, game.r_p, game.r_e).require()
        kappa = game.q / (np.maximum(game.r_p, game.r_e) * (game.lam_p - game.lam_e))
        keys = [(game.q[j], game.r_p[j], game.r_e[j]) if tie_axes else j for j in range(game.n)]
        firsts = list(dict.fromkeys(keys))
        groups = np.array([firsts.index(key) for key in keys], dtype=int)
        s = np.linspace(0.0, span, _GRID + 1)[1:]
        M = np.zeros((k * len(firsts), k * len(firsts)))
        checks = []
        for g, j in enumerate(keys.index(key) for key in firsts):
            R = np.linalg.qr(_raw_slopes(s, kappa[j])[:, cols] / np.sqrt(s.size), mode="r")
            M[k * g:k * (g + 1), k * g:k * (g + 1)] = np.linalg.inv(R * np.sign(np.diag(R))[:, None])
            c2 = (game.lam_p / game.r_p[j] - game.lam_e / game.r_e[j]) / 4.0
            checks.append(_SlopeCheck.build(span, float(kappa[j]), cols, float(np.sqrt(game.q[j] / c2))))
        return cls(readonly(kappa), readonly(groups, int), len(firsts), span, tuple(functions), readonly(M),
                   readonly(cols, int), tuple(checks))

    @property
    def n(self) -> int:
        """Number of axes."""
        return int(self.kappa.size)

    @property
    def n_functions(self) -> int:
        """Functions per group."""
        return len(self.functions)

    @property
    def n_weights(self) -> int:
        return self.n_functions * self.n_groups

    @property
    def labels(self) -> tuple[str, ...]:
        """One label per raw weight, e.g. ``"axes 0,1,2: |d|^3"``."""
        out = []
        for g in range(self.n_groups):
            axes = ",".join(str(j) for j in np.flatnonzero(self.group_of_axis == g))
            out += [f"axes {axes}: {f}" for f in self.functions]
        return tuple(out)

    def axis_weights(self, W_raw: NDArray) -> NDArray:
        """``(n, k)``: the raw weights each axis uses."""
        return np.asarray(W_raw, dtype=float).reshape(self.n_groups, self.n_functions)[self.group_of_axis]

    def raw_values(self, delta: NDArray) -> NDArray:
        """``phi(delta)``, ``(..., n_w)``."""
        f = _raw_values(delta, self.kappa)[..., self._columns]
        out = np.zeros(delta.shape[:-1] + (self.n_groups, self.n_functions))
        for g in range(self.n_groups):
            out[..., g, :] = f[..., self.group_of_axis == g, :].sum(axis=-2)
        return out.reshape(delta.shape[:-1] + (self.n_weights,))

    def gradient(self, W_raw: NDArray, delta: NDArray) -> NDArray:
        """``grad (W_raw' phi)(delta)``, shape of ``delta``."""
        fp = _raw_slopes(delta, self.kappa)[..., self._columns]
        return np.sum(fp * self.axis_weights(W_raw), axis=-1)

    def admissible(self, W_raw: NDArray) -> bool:
        """Every group's ``dV_j / d|d_j| > MARGIN k0 |d_j|`` on ``(0, 2 span]`` (``k0 = sqrt(q / c2)``, the
        exact value's slope at 0): the policies close on every axis at least at ``MARGIN`` times the
        exact rate near 0, so a game played with them cannot stall (see ``_SlopeCheck``)."""
        Wg = np.asarray(W_raw, dtype=float).reshape(self.n_groups, self.n_functions)
        return all(c.holds(w) for c, w in zip(self._checks, Wg))


def _positive(x, name: str) -> float:
    if isinstance(x, bool) or np.ndim(x) != 0:
        raise ParameterError(f"{name} must be a positive finite number, got {x!r}")
    v = float(x)
    if np.isnan(v) or np.isinf(v):
        raise NotFiniteError(f"{name} must be finite, got {v}")
    if v <= 0.0:
        raise ParameterError(f"{name} must be positive, got {v}")
    return v


def _as_delta(delta: ArrayLike, n: int) -> NDArray:
    d = np.asarray(delta, dtype=float)
    if d.ndim < 1 or d.shape[-1] != n:
        raise ShapeError(f"delta must have shape (..., {n}), got {d.shape}")
    if not np.all(np.isfinite(d)):
        raise NotFiniteError("delta contains NaN or infinity; pass finite relative positions [m]")
    return d


def _as_weights(W: ArrayLike, basis: CriticBasis, name: str = "W") -> NDArray:
    w = np.asarray(W, dtype=float)
    if w.shape != (basis.n_weights,):
        raise ShapeError(f"{name} must have shape ({basis.n_weights},) (raw weights, see CriticBasis.labels), "
                         f"got {w.shape}")
    if not np.all(np.isfinite(w)):
        raise NotFiniteError(f"{name} contains NaN or infinity")
    return w


def critic_value(W: ArrayLike, delta: ArrayLike, basis: CriticBasis) -> NDArray:
    """``V(delta) = W' phi(delta)`` (3.41) with raw weights ``W``; shape ``delta.shape[:-1]``."""
    return basis.raw_values(_as_delta(delta, basis.n)) @ _as_weights(W, basis)


def critic_gradient(W: ArrayLike, delta: ArrayLike, basis: CriticBasis) -> NDArray:
    """``grad V(delta) = (d phi / d delta)' W`` (3.41 with the gradient of the basis; seed-notes P14);
    shape of ``delta``."""
    return basis.gradient(_as_weights(W, basis), _as_delta(delta, basis.n))
